// Tracking: the assignment solvers against brute force, and the
// MOTChallenge scores against the devkit's figures for the CEM tracker on
// TUD-Campus.
#include "ppd/track/assignment.hpp"
#include "ppd/track/mot_metrics.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

using namespace ppd::track;
using ppd::test::sharedData;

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

bool haveTud() { return std::filesystem::exists(sharedData() + "/mot/TUD-Campus/gt.txt"); }
std::string tud(const char* file) { return sharedData() + "/mot/TUD-Campus/" + file; }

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

TEST(MotMetrics, SwitchesFragmentationsAndTheDevkitRules) {
  // One object over six frames; the result misses frame 3, has another id
  // in frame 4 and the first id again from frame 5: two switches (to 11, and
  // back to 10), one fragmentation (the miss between matches).
  std::vector<MotBox> gt, res;
  const int ids[] = {10, 10, 0, 11, 10, 10};
  for (int f = 1; f <= 6; f++) {
    gt.push_back({f, 1, cv::Rect2d(100, 100, 50, 100), 1, -1, -1});
    if (ids[f - 1]) res.push_back({f, ids[f - 1], cv::Rect2d(105, 100, 50, 100), -1, -1, -1});
  }
  MotMetrics m = evaluateMot(gt, res);
  EXPECT_EQ(m.misses, 1);
  EXPECT_EQ(m.false_positives, 0);
  EXPECT_EQ(m.id_switches, 2);
  EXPECT_EQ(m.fragmentations, 1);
  EXPECT_NEAR(m.mota, 0.5, 1e-12);
  EXPECT_NEAR(m.motp, 10.0 / 55.0, 1e-12);  // IoU 45/55 in every matched frame
  EXPECT_EQ(m.idtp, 4);  // id 10 shares four frames with the object
  EXPECT_EQ(m.mostly_tracked, 1);

  // Ground truth with conf 0 is not scored; with MOT16 classes, a result on
  // a static person (7) is dropped rather than counted false.
  gt = {{1, 1, cv::Rect2d(0, 0, 10, 20), 1, 1, 1.0}, {1, 2, cv::Rect2d(100, 0, 10, 20), 0, 1, 1.0},
        {1, 3, cv::Rect2d(200, 0, 10, 20), 0, 7, 1.0}};
  res = {{1, 5, cv::Rect2d(0, 0, 10, 20), -1, -1, -1}, {1, 6, cv::Rect2d(200, 0, 10, 20), -1, -1, -1}};
  m = evaluateMot(gt, res);
  EXPECT_EQ(m.gt_boxes, 1);
  EXPECT_EQ(m.dropped_gt, 2);
  EXPECT_EQ(m.dropped_results, 1);
  EXPECT_EQ(m.false_positives, 0);
  EXPECT_NEAR(m.mota, 1.0, 1e-12);
}

TEST(MotMetrics, ReproducesTheDevkitOnTheCemTrackerOnTudCampus) {
  if (!haveTud()) GTEST_SKIP() << "no mot/TUD-Campus under PPD_SHARED_DATA=" << sharedData();
  const MotMetrics m = evaluateMot(readMotCsv(tud("gt.txt")), readMotCsv(tud("cem-tracker.txt")));
  // ../shared/data/README.md, section mot/.
  EXPECT_NEAR(m.idf1, 0.557659, 1e-3);
  EXPECT_NEAR(m.idp, 0.729730, 1e-3);
  EXPECT_NEAR(m.idr, 0.451253, 1e-3);
  EXPECT_NEAR(m.recall, 0.582173, 1e-3);
  EXPECT_NEAR(m.precision, 0.941441, 1e-3);
  EXPECT_EQ(m.gt_tracks, 8);
  EXPECT_EQ(m.mostly_tracked, 1);
  EXPECT_EQ(m.partially_tracked, 6);
  EXPECT_EQ(m.mostly_lost, 1);
  EXPECT_EQ(m.false_positives, 13);
  EXPECT_EQ(m.misses, 150);
  EXPECT_EQ(m.id_switches, 7);
  EXPECT_EQ(m.fragmentations, 7);
  EXPECT_NEAR(m.mota, 0.526462, 1e-3);
  EXPECT_NEAR(m.motp, 0.277201, 1e-3);
}

TEST(MotMetrics, SingleObjectMeasures) {
  // Overlaps 1, 0.6, 1/3 and 0 (no result box in frame 4).
  const std::vector<MotBox> truth = {{1, 1, cv::Rect2d(0, 0, 10, 10)},
                                     {2, 1, cv::Rect2d(0, 0, 10, 10)},
                                     {3, 1, cv::Rect2d(0, 0, 10, 10)},
                                     {4, 1, cv::Rect2d(0, 0, 10, 10)}};
  const std::vector<MotBox> result = {{1, 7, cv::Rect2d(0, 0, 10, 10)},
                                      {2, 7, cv::Rect2d(0, 0, 10, 6)},
                                      {3, 7, cv::Rect2d(5, 0, 10, 10)}};
  const SingleObjectScore s = scoreSingleObject(truth, result);
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.successes, 2);
  EXPECT_NEAR(s.accuracy, (1 + 0.6 + 1.0 / 3) / 4, 1e-12);
  EXPECT_NEAR(s.success_rate, 0.5, 1e-12);
}
