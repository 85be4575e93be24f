#include "ppd/track/assignment.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::track {

void CostMatrix::assign(int rows, int cols, double value) {
  rows_ = std::max(rows, 0);
  cols_ = std::max(cols, 0);
  data_.assign(static_cast<std::size_t>(rows_) * cols_, value);
}

namespace {

bool admissible(double c, double gate) { return std::isfinite(c) && c <= gate; }

void clear(Assignment& out, int rows, int cols) {
  out.col_of_row.assign(rows, -1);
  out.row_of_col.assign(cols, -1);
  out.matches = 0;
  out.cost = 0;
}

void keep(Assignment& out, int r, int c, double cost) {
  out.col_of_row[r] = c;
  out.row_of_col[c] = r;
  out.matches++;
  out.cost += cost;
}

}  // namespace

void Assigner::hungarian(const CostMatrix& cost, double gate, Assignment& out) {
  const int rows = cost.rows(), cols = cost.cols();
  clear(out, rows, cols);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int r = 0; r < rows; r++)
    for (int c = 0; c < cols; c++)
      if (admissible(cost(r, c), gate)) {
        lo = std::min(lo, cost(r, c));
        hi = std::max(hi, cost(r, c));
      }
  if (lo > hi) return;  // nothing admissible

  // The solver runs over the shorter side (n <= m), every one of its rows
  // assigned, and sees an inadmissible pair at a made-up cost. At the gate,
  // such a pair is worth as much as leaving its row unmatched, so the sum
  // minimised is that of (cost - gate) over the admissible pairs. Without a
  // gate it is so high that one admissible pair more always outweighs it:
  // with n pairs, hi + n (hi - lo) + 1.
  const bool transposed = rows > cols;
  const int n = transposed ? cols : rows, m = transposed ? rows : cols;
  const double forbidden = std::isfinite(gate) ? gate : hi + n * (hi - lo) + 1;
  auto at = [&](int i, int j) {
    const double c = transposed ? cost(j, i) : cost(i, j);
    return admissible(c, gate) ? c : forbidden;
  };

  // Index 0 of the column arrays is a virtual column that holds the row
  // being inserted; rows and columns are 1-based inside.
  const double inf = std::numeric_limits<double>::infinity();
  u_.assign(n + 1, 0);
  v_.assign(m + 1, 0);
  owner_.assign(m + 1, 0);
  via_.assign(m + 1, 0);
  for (int i = 1; i <= n; i++) {
    owner_[0] = i;
    int col = 0;
    min_to_.assign(m + 1, inf);
    visited_.assign(m + 1, 0);
    // Dijkstra on reduced costs from row i until a free column is reached.
    do {
      visited_[col] = 1;
      const int row = owner_[col];
      double delta = inf;
      int next = 0;
      for (int j = 1; j <= m; j++) {
        if (visited_[j]) continue;
        const double reduced = at(row - 1, j - 1) - u_[row] - v_[j];
        if (reduced < min_to_[j]) {
          min_to_[j] = reduced;
          via_[j] = col;
        }
        if (min_to_[j] < delta) {
          delta = min_to_[j];
          next = j;
        }
      }
      for (int j = 0; j <= m; j++) {
        if (visited_[j]) {
          u_[owner_[j]] += delta;
          v_[j] -= delta;
        } else {
          min_to_[j] -= delta;
        }
      }
      col = next;
    } while (owner_[col] != 0);
    // Flip the alternating path back to the virtual column.
    while (col != 0) {
      const int prev = via_[col];
      owner_[col] = owner_[prev];
      col = prev;
    }
  }
  for (int j = 1; j <= m; j++) {
    if (owner_[j] == 0) continue;
    const int r = transposed ? j - 1 : owner_[j] - 1;
    const int c = transposed ? owner_[j] - 1 : j - 1;
    if (admissible(cost(r, c), gate)) keep(out, r, c, cost(r, c));
  }
}

void Assigner::greedy(const CostMatrix& cost, double gate, Assignment& out) {
  const int rows = cost.rows(), cols = cost.cols();
  clear(out, rows, cols);
  pairs_.clear();
  for (int r = 0; r < rows; r++)
    for (int c = 0; c < cols; c++)
      if (admissible(cost(r, c), gate)) pairs_.emplace_back(cost(r, c), r * cols + c);
  // (cost, row-major index): equal costs fall to the lower row, then column.
  std::sort(pairs_.begin(), pairs_.end());
  const int most = std::min(rows, cols);
  for (const auto& [c, index] : pairs_) {
    const int r = index / cols, col = index % cols;
    if (out.col_of_row[r] >= 0 || out.row_of_col[col] >= 0) continue;
    keep(out, r, col, c);
    if (out.matches == most) break;
  }
}

Assignment hungarianAssignment(const CostMatrix& cost, double gate) {
  Assignment a;
  Assigner().hungarian(cost, gate, a);
  return a;
}

Assignment greedyAssignment(const CostMatrix& cost, double gate) {
  Assignment a;
  Assigner().greedy(cost, gate, a);
  return a;
}

}  // namespace ppd::track
