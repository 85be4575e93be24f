// Matching rows to columns of a cost matrix (tracks to detections, ground
// truth to hypotheses): the optimal rectangular assignment (shortest
// augmenting paths, Jonker-Volgenant style, O(n²m)) and the greedy
// best-pair-first matching of the paper (section 6). A pair is admissible when
// its cost is finite and at most the gate; no other pair is ever matched.
//
// An Assigner keeps its work space between calls and writes into an
// Assignment whose vectors it reuses: once sizes have been seen, solving
// allocates nothing.
#pragma once

#include <limits>
#include <utility>
#include <vector>

namespace ppd::track {

// Dense, row-major. assign() keeps the capacity, so a matrix reused frame
// after frame stops allocating.
class CostMatrix {
 public:
  CostMatrix() = default;
  CostMatrix(int rows, int cols, double value = 0) { assign(rows, cols, value); }
  void assign(int rows, int cols, double value = 0);
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  double& operator()(int r, int c) { return data_[static_cast<std::size_t>(r) * cols_ + c]; }
  double operator()(int r, int c) const { return data_[static_cast<std::size_t>(r) * cols_ + c]; }

 private:
  int rows_ = 0, cols_ = 0;
  std::vector<double> data_;
};

struct Assignment {
  std::vector<int> col_of_row;  // matched column of each row, -1 for none
  std::vector<int> row_of_col;  // matched row of each column, -1 for none
  int matches = 0;
  double cost = 0;  // sum over the matched pairs
};

enum class AssignmentMethod { Greedy, Hungarian };

inline constexpr double kNoGate = std::numeric_limits<double>::infinity();

class Assigner {
 public:
  // The optimal matching. With a finite gate, the one with the largest sum
  // of (gate - cost) over its pairs: leaving a row and a column unmatched is
  // as good as a pair at the gate, so a poor pair never displaces two good
  // ones. Without a gate (kNoGate: only non-finite costs are barred), the
  // most pairs and of those the cheapest, as the MOTChallenge devkit matches.
  void hungarian(const CostMatrix& cost, double gate, Assignment& out);
  // Repeatedly the cheapest admissible pair whose row and column are both
  // free; ties go to the lower row, then the lower column.
  void greedy(const CostMatrix& cost, double gate, Assignment& out);
  void solve(AssignmentMethod method, const CostMatrix& cost, double gate, Assignment& out) {
    method == AssignmentMethod::Greedy ? greedy(cost, gate, out) : hungarian(cost, gate, out);
  }

 private:
  std::vector<double> u_, v_, min_to_;   // potentials and reduced path costs
  std::vector<int> owner_, via_;         // column -> row, column -> previous column
  std::vector<char> visited_;
  std::vector<std::pair<double, int>> pairs_;  // greedy: cost, flat index
};

// One-off forms (they allocate).
Assignment hungarianAssignment(const CostMatrix& cost, double gate = kNoGate);
Assignment greedyAssignment(const CostMatrix& cost, double gate = kNoGate);

}  // namespace ppd::track
