// Tracking: the assignment solvers against brute force.
#include "ppd/track/assignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace ppd::track;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The best objective over every partial matching: the most admissible pairs,
// then the least cost (no gate); or the largest sum of gate - cost.
struct Best {
  int pairs = -1;
  double value = 0;
};
void bruteForce(const CostMatrix& c, double gate, int row, std::vector<char>& used, int pairs, double value,
                Best& best) {
  if (row == c.rows()) {
    const bool gated = std::isfinite(gate);
    const bool better = gated ? value > best.value + 1e-12 || best.pairs < 0
                              : pairs > best.pairs || (pairs == best.pairs && value < best.value - 1e-12);
    if (better) best = {pairs, value};
    return;
  }
  bruteForce(c, gate, row + 1, used, pairs, value, best);
  for (int j = 0; j < c.cols(); j++) {
    const double v = c(row, j);
    if (used[j] || !std::isfinite(v) || v > gate) continue;
    used[j] = 1;
    bruteForce(c, gate, row + 1, used, pairs + 1, value + (std::isfinite(gate) ? gate - v : v), best);
    used[j] = 0;
  }
}

}  // namespace

TEST(Assignment, HungarianIsOptimalOnRandomSmallMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cost(0, 1);
  Assigner solver;
  Assignment a;
  for (int trial = 0; trial < 600; trial++) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    CostMatrix c(rows, cols);
    for (int r = 0; r < rows; r++)
      for (int k = 0; k < cols; k++) c(r, k) = rng() % 5 == 0 ? kInf : std::round(cost(rng) * 20) / 20;  // ties too
    for (double gate : {kNoGate, 0.6}) {
      Best best;
      std::vector<char> used(cols, 0);
      bruteForce(c, gate, 0, used, 0, 0, best);
      solver.hungarian(c, gate, a);
      double value = 0;
      int pairs = 0;
      for (int r = 0; r < rows; r++) {
        const int k = a.col_of_row[r];
        if (k < 0) continue;
        ASSERT_EQ(a.row_of_col[k], r);
        ASSERT_TRUE(std::isfinite(c(r, k)) && c(r, k) <= gate);
        value += std::isfinite(gate) ? gate - c(r, k) : c(r, k);
        pairs++;
      }
      ASSERT_EQ(pairs, a.matches);
      if (!std::isfinite(gate)) {
        ASSERT_EQ(pairs, best.pairs) << "trial " << trial;
      }
      ASSERT_NEAR(value, best.value, 1e-9) << "trial " << trial << " gate " << gate;
    }
  }
}

TEST(Assignment, GreedyTakesTheBestPairFirstAndRespectsTheGate) {
  CostMatrix c(2, 2);
  c(0, 0) = 0.1, c(0, 1) = 0.2, c(1, 0) = 0.15, c(1, 1) = 0.9;
  const Assignment g = greedyAssignment(c, 1.0);
  EXPECT_EQ(g.col_of_row[0], 0);
  EXPECT_EQ(g.col_of_row[1], 1);
  EXPECT_NEAR(g.cost, 1.0, 1e-12);
  // The optimum swaps: 0.2 + 0.15 saves more against the gate than 0.1 + 0.9.
  const Assignment h = hungarianAssignment(c, 1.0);
  EXPECT_EQ(h.col_of_row[0], 1);
  EXPECT_EQ(h.col_of_row[1], 0);
  // Above the gate nothing matches, however free.
  const Assignment gated = greedyAssignment(c, 0.5);
  EXPECT_EQ(gated.matches, 1);
  EXPECT_EQ(gated.col_of_row[0], 0);
  EXPECT_EQ(gated.col_of_row[1], -1);
  // Equal costs: the lower row, then the lower column.
  CostMatrix tie(2, 3, 0.5);
  const Assignment t = greedyAssignment(tie);
  EXPECT_EQ(t.col_of_row[0], 0);
  EXPECT_EQ(t.col_of_row[1], 1);
  EXPECT_EQ(t.row_of_col[2], -1);
  // Empty and all-barred matrices.
  EXPECT_EQ(greedyAssignment(CostMatrix(0, 3)).matches, 0);
  EXPECT_EQ(hungarianAssignment(CostMatrix(3, 0)).matches, 0);
  EXPECT_EQ(hungarianAssignment(CostMatrix(2, 2, kInf)).matches, 0);
}
