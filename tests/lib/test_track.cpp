// Tracking: the assignment solvers against brute force, the MOTChallenge
// scores against the devkit's figures for the CEM tracker on TUD-Campus, and
// the tracker itself: identities through a crossing and through missed
// detections, nothing from nothing, bad input refused or skipped, and a
// steady state that allocates nothing.
#include "ppd/track/assignment.hpp"
#include "ppd/track/flatness.hpp"
#include "ppd/track/mot_metrics.hpp"
#include "ppd/track/mot_sequence.hpp"
#include "ppd/track/multi_object_tracker.hpp"
#include "ppd/track/road_user_tracker.hpp"
#include "ppd/track/visual_trackers.hpp"

#include <opencv2/imgproc.hpp>

#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <new>
#include <optional>
#include <random>
#include <sstream>
#include <set>
#include <stdexcept>

using namespace ppd::track;
using ppd::det::Detection;
using ppd::det::ObjectClass;
using ppd::test::sharedData;

// Counts allocations, for the steady-state test.
static long g_allocations = 0;
void* operator new(std::size_t n) {
  g_allocations++;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// GCC 12 takes the malloc behind operator new for a mismatch once these are
// inlined into std::vector's code; they are the matching pair.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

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

Detection pedestrian(float x, float y, float w = 40, float h = 100, float score = 0.95f) {
  Detection d;
  d.box = cv::Rect2f(x, y, w, h);
  d.object_class = ObjectClass::Pedestrian;
  d.score = score;
  return d;
}

Detection vehicle(float x, float y, float w = 120, float h = 70, float score = 0.95f) {
  Detection d = pedestrian(x, y, w, h, score);
  d.object_class = ObjectClass::Vehicle;
  d.vehicle_type = ppd::det::VehicleType::Car;
  return d;
}

// The id reported on detection `index` of the last frame, or 0.
int idOn(const std::vector<TrackedObject>& report, int index) {
  for (const TrackedObject& o : report)
    if (o.detection == index) return o.id;
  return 0;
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

TEST(Tracker, BeatsSortOnTudCampusDetectionsAlone) {
  if (!haveTud()) GTEST_SKIP() << "no mot/TUD-Campus under PPD_SHARED_DATA=" << sharedData();
  const auto det = readMotCsv(tud("det.txt"));
  const auto gt = readMotCsv(tud("gt.txt"));
  for (AssignmentMethod method : {AssignmentMethod::Greedy, AssignmentMethod::Hungarian}) {
    TrackerParams p;
    p.method = method;
    const MotMetrics m = evaluateMot(gt, trackMotDetections(det, p, 25));
    EXPECT_GT(m.mota, 0.627) << "method " << int(method);  // SORT on the same detections
    EXPECT_LE(m.id_switches, 6);
  }
}

TEST(Tracker, TwoObjectsCrossingKeepTheirIdentities) {
  // A walks right, B left, 8 px a frame, crossing at frame 20 a few pixels
  // apart vertically; in the second run B is hidden behind A for frames 18-22.
  for (bool occluded : {false, true}) {
    for (AssignmentMethod method : {AssignmentMethod::Greedy, AssignmentMethod::Hungarian}) {
      TrackerParams p;
      p.method = method;
      MultiObjectTracker tracker(p);
      int id_a = 0, id_b = 0;
      for (int k = 0; k < 40; k++) {
        std::vector<Detection> d = {pedestrian(140 + 8.0f * k, 200), pedestrian(460 - 8.0f * k, 206)};
        if (occluded && k >= 18 && k <= 22) d.pop_back();
        const auto& report = tracker.update(k / 25.0, d);
        if (k < 3) continue;  // not confirmed yet
        const int a = idOn(report, 0), b = d.size() > 1 ? idOn(report, 1) : -1;
        if (k == 3) id_a = a, id_b = b;
        ASSERT_EQ(a, id_a) << "frame " << k << " occluded " << occluded;
        if (b >= 0) {
          ASSERT_EQ(b, id_b) << "frame " << k << " occluded " << occluded;
        }
      }
      EXPECT_NE(id_a, 0);
      EXPECT_NE(id_b, 0);
      EXPECT_NE(id_a, id_b);
    }
  }
}

TEST(Tracker, NothingFromAnEmptyStream) {
  MultiObjectTracker tracker;
  const std::vector<Detection> none;
  for (int k = 0; k < 100; k++) EXPECT_TRUE(tracker.update(k / 25.0, none).empty());
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_TRUE(trackMotDetections({}, TrackerParams()).empty());
}

TEST(Tracker, CoastsThroughMissedDetectionsKeepingTheId) {
  TrackerParams p;
  MultiObjectTracker tracker(p);
  int id = 0;
  for (int k = 0; k < 30; k++) {
    std::vector<Detection> d;
    const bool hidden = k >= 10 && k < 16;  // six frames missed
    if (!hidden) d.push_back(pedestrian(100 + 5.0f * k, 200));
    const auto& report = tracker.update(k / 25.0, d);
    if (k < p.min_hits - 1) {
      EXPECT_TRUE(report.empty()) << "frame " << k;  // tentative
    } else if (hidden) {
      // Reported at its prediction for `report_lost` frames, then kept quietly.
      const int missed = k - 9;
      ASSERT_EQ(report.size(), missed <= p.report_lost ? 1u : 0u) << "frame " << k;
      if (!report.empty()) {
        EXPECT_TRUE(report[0].predicted);
        EXPECT_EQ(report[0].id, id);
        EXPECT_NEAR(report[0].box.x, 100 + 5.0f * k, 3.0f);  // where it would be
      }
      ASSERT_EQ(tracker.tracks().size(), 1u);
      EXPECT_EQ(tracker.tracks()[0].state, TrackState::Lost);
    } else {
      ASSERT_EQ(report.size(), 1u) << "frame " << k;
      if (!id) id = report[0].id;
      EXPECT_EQ(report[0].id, id) << "frame " << k;
      EXPECT_FALSE(report[0].predicted);
    }
  }
  // Missed longer than max_age, it is removed (and says so once).
  const std::vector<Detection> none;
  for (int k = 30; k <= 30 + p.max_age; k++) tracker.update(k / 25.0, none);
  EXPECT_TRUE(tracker.tracks().empty());
  ASSERT_EQ(tracker.removedIds().size(), 1u);
  EXPECT_EQ(tracker.removedIds()[0], id);
}

TEST(Tracker, ClassesStayApartAndTheRoadDistanceCounts) {
  TrackerParams p;
  p.min_hits = 1;
  MultiObjectTracker tracker(p);
  Detection person = pedestrian(100, 100);
  Detection car = person;
  car.object_class = ObjectClass::Vehicle;
  const int person_id = tracker.update(0.0, {person})[0].id;
  const auto& report = tracker.update(0.04, {car});
  // A new vehicle track; the pedestrian's is lost (reported at its prediction).
  ASSERT_EQ(report.size(), 2u);
  EXPECT_EQ(idOn(report, -1), person_id);
  EXPECT_NE(idOn(report, 0), person_id);
  EXPECT_EQ(tracker.tracks()[0].state, TrackState::Lost);
  EXPECT_EQ(tracker.tracks()[1].object_class, ObjectClass::Vehicle);

  // Two equally overlapping detections: the one near on the road wins.
  MultiObjectTracker t2(p);
  Detection a = pedestrian(100, 100);
  a.has_ground = true;
  a.ground = {0, 10};
  const int id = t2.update(0.0, {a})[0].id;
  Detection left = pedestrian(95, 100), right = pedestrian(105, 100);
  left.has_ground = right.has_ground = true;
  left.ground = {-3, 10};
  right.ground = {0.2, 10};
  EXPECT_EQ(idOn(t2.update(0.04, {left, right}), 1), id);
}

TEST(Tracker, AVisualMeasurementKeepsATrackAliveButDoesNotConfirmIt) {
  TrackerParams p;
  p.max_age = 2;
  MultiObjectTracker tracker(p);
  for (int k = 0; k < 3; k++) tracker.update(k / 25.0, {pedestrian(100, 100)});
  ASSERT_EQ(tracker.tracks()[0].state, TrackState::Confirmed);
  for (int k = 3; k < 10; k++) {
    tracker.predict(k / 25.0);
    tracker.associate({});
    ASSERT_EQ(tracker.unmatchedTracks().size(), 1u);
    tracker.correct(tracker.unmatchedTracks()[0], cv::Rect2f(100, 100, 40, 100));
    const auto& report = tracker.finish();
    ASSERT_EQ(report.size(), 1u) << "frame " << k;
    EXPECT_FALSE(report[0].predicted);
  }
  EXPECT_EQ(tracker.tracks()[0].hits, 3);
  EXPECT_THROW(tracker.correct(5, cv::Rect2f(0, 0, 1, 1)), std::out_of_range);
}

TEST(Tracker, DegenerateInputIsSkippedOrRefused) {
  MultiObjectTracker tracker(TrackerParams{});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < 10; k++) {
    std::vector<Detection> d = {pedestrian(10, 10, 0, 0), pedestrian(50, 10, 40, 0), pedestrian(90, 10, 40, 100, nan),
                                pedestrian(nan, 10), pedestrian(200, 10, -5, 100)};
    EXPECT_TRUE(tracker.update(k / 25.0, d).empty());
  }
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_THROW(tracker.update(0.1, {}), std::invalid_argument);  // back in time
  EXPECT_THROW(tracker.update(nan, {}), std::invalid_argument);

  // A malformed line names the file and the line.
  for (const char* bad : {"1,2,3\n", "1,-1,a,b,c,d\n", "1.5,1,0,0,1,1\n", "1,1,0,0,-1,1\n", "1,1,nan,0,1,1\n"}) {
    std::istringstream in(std::string("1,1,0,0,10,10,1\n") + bad);
    try {
      parseMotCsv(in, "x.csv");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("x.csv:2"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(readMotCsv("/nonexistent/gt.txt"), std::runtime_error);
  // Blank lines are fine; zero-size boxes count as objects nothing matches.
  std::istringstream ok("\n1,1,0,0,0,0,1\n\n2,1,0,0,10,10,1\n");
  const auto boxes = parseMotCsv(ok);
  ASSERT_EQ(boxes.size(), 2u);
  const MotMetrics m = evaluateMot(boxes, boxes);
  EXPECT_EQ(m.misses, 1);
  EXPECT_EQ(m.false_positives, 1);
  // Duplicate ids within a frame are refused.
  EXPECT_THROW(evaluateMot(boxes, {boxes[1], boxes[1]}), std::invalid_argument);

  // Unsorted frames: the same scores and the same tracks as sorted ones.
  std::vector<MotBox> det, shuffled;
  for (int f = 1; f <= 20; f++) det.push_back({f, -1, cv::Rect2d(10.0 * f, 50, 40, 100), 0.99, -1, -1});
  shuffled.assign(det.rbegin(), det.rend());
  const auto sorted_run = trackMotDetections(det, TrackerParams());
  const auto shuffled_run = trackMotDetections(shuffled, TrackerParams());
  ASSERT_EQ(sorted_run.size(), shuffled_run.size());
  for (std::size_t i = 0; i < sorted_run.size(); i++) {
    EXPECT_EQ(sorted_run[i].frame, shuffled_run[i].frame);
    EXPECT_EQ(sorted_run[i].id, shuffled_run[i].id);
  }
  std::vector<MotBox> truth = det;
  for (MotBox& b : truth) b.id = 1, b.confidence = 1;
  const MotMetrics in_order = evaluateMot(truth, sorted_run);
  EXPECT_GT(in_order.mota, 0.8);
  EXPECT_EQ(evaluateMot(std::vector<MotBox>(truth.rbegin(), truth.rend()), shuffled_run).mota, in_order.mota);
}

TEST(Tracker, SteadyStateAllocatesNothing) {
  for (AssignmentMethod method : {AssignmentMethod::Greedy, AssignmentMethod::Hungarian}) {
    TrackerParams p;
    p.method = method;
    MultiObjectTracker tracker(p);
    std::vector<Detection> d;
    for (int i = 0; i < 20; i++) d.push_back(pedestrian(60.0f * i, 100 + 10.0f * (i % 3)));
    auto step = [&](int k) {
      for (int i = 0; i < 20; i++) d[i].box.x = 60.0f * i + 2.0f * k;
      tracker.update(k / 25.0, d);
    };
    for (int k = 0; k < 10; k++) step(k);
    const long before = g_allocations;
    for (int k = 10; k < 100; k++) step(k);
    EXPECT_EQ(g_allocations - before, 0) << "method " << int(method);
    EXPECT_EQ(tracker.tracks().size(), 20u);
  }
}

// ---- road positions, visual trackers, the tracker with both --------------------

namespace {

// A road 1.4 m under a level 1000 px camera, 1280x720.
ppd::GroundPlane testRoad() {
  ppd::Intrinsics k;
  k.fx = k.fy = 1000;
  k.cx = 640;
  k.cy = 360;
  k.width = 1280;
  k.height = 720;
  return ppd::GroundPlane(k, {1.4, 0.0});
}

// The ego car driving straight ahead at `speed` (m/s), at time `t` (s).
EgoPose driving(double speed, double t) {
  EgoPose ego;
  ego.z = speed * t;
  ego.speed = speed;
  return ego;
}

// A car's detection (1.8 x 1.5 m rear face, score 0.9) with its rear face
// at `rear` (ego frame) on `road` seen by a 1000 px camera; nothing behind
// the camera.
std::optional<Detection> carSeenAt(const ppd::GroundPlane& road, const cv::Vec2d& rear) {
  const auto bottom = road.groundToImage({rear[0], rear[1]});
  if (!bottom || !(rear[1] > 0)) return std::nullopt;
  const double h = 1.5 * 1000 / rear[1];
  Detection d;
  d.object_class = ObjectClass::Vehicle;
  d.vehicle_type = ppd::det::VehicleType::Car;
  d.score = 0.9f;
  d.box = cv::Rect2f(float(bottom->x - 0.6 * h), float(bottom->y - h), float(1.2 * h), float(h));
  d.has_ground = true;
  d.ground = {rear[0], rear[1]};
  return d;
}

// Blocks of random colour, the same every call, and on it `boxes`, each an
// upper and a lower half of two colours with a little pattern.
cv::Mat scene(const std::vector<cv::Rect>& boxes, cv::Size size = {640, 360}) {
  cv::Mat small(size.height / 8, size.width / 8, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::Mat img;
  cv::resize(small, img, size, 0, 0, cv::INTER_NEAREST);
  for (const cv::Rect& b : boxes) {
    const cv::Rect upper(b.x, b.y, b.width, b.height / 2), lower(b.x, b.y + b.height / 2, b.width, b.height - b.height / 2);
    img(upper & cv::Rect(cv::Point(), size)).setTo(cv::Scalar(30, 40, 220));
    img(lower & cv::Rect(cv::Point(), size)).setTo(cv::Scalar(200, 60, 20));
    cv::rectangle(img, cv::Rect(b.x + b.width / 4, b.y + b.height / 8, b.width / 2, b.height / 6), cv::Scalar(20, 200, 230),
                  cv::FILLED);
  }
  return img;
}

}  // namespace

TEST(GroundFilter, ConvergesOnAConstantVelocityTargetSeenFromAMovingCar) {
  // The ego car drives at 12 m/s, turning gently; the target drives at
  // (1.5, 10) m/s from 20 m ahead. Measurements: its road point seen through
  // the homography with 1.5 px noise, every 1/30 s for 4 s.
  const ppd::GroundPlane road = testRoad();
  GroundKalmanFilter f;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1.5);
  const double dt = 1 / 30.0, yaw_rate = 0.05;
  GroundState s;
  EgoPose ego;
  for (int k = 0; k <= 120; k++) {
    const double t = k * dt;
    ego.yaw = yaw_rate * t;
    ego.speed = 12;
    ego.yaw_rate = yaw_rate;
    // Exact for a constant turn: the arc.
    ego.x = 12 / yaw_rate * (1 - std::cos(ego.yaw));
    ego.z = 12 / yaw_rate * std::sin(ego.yaw);
    const cv::Vec2d target(-3 + 1.5 * t, 20 + 10 * t);
    const cv::Vec2d seen = ego.toEgo(target);
    const auto pixel = road.groundToImage({seen[0], seen[1]});
    ASSERT_TRUE(pixel.has_value());
    const cv::Point2d noisy(pixel->x + n(rng), pixel->y + n(rng));
    const auto g = road.imageToGround(noisy);
    ASSERT_TRUE(g.has_value());
    f.predict(k ? dt : 0);
    ASSERT_TRUE(f.correct({g->x, g->y}, noisy, 0, road, ego));
    s = f.state(ego);
    if (k == 120) {
      EXPECT_NEAR(s.world[0], target[0], 0.3);
      EXPECT_NEAR(s.world[1], target[1], 0.5);
      EXPECT_NEAR(s.ego[0], seen[0], 0.5);
      EXPECT_NEAR(s.ego[1], seen[1], 0.5);
    }
  }
  EXPECT_NEAR(s.world_velocity[0], 1.5, 0.3);
  EXPECT_NEAR(s.world_velocity[1], 10.0, 0.3);
  EXPECT_NEAR(s.heading, std::atan2(1.5, 10.0), 0.05);
  EXPECT_LT(cv::norm(s.world_acceleration), 1.0);
  // Relative velocity is d/dt of the ego-relative position: compare with a difference.
  EgoPose later = ego;
  const double h = 1e-3;
  later.yaw += yaw_rate * h;
  later.x = 12 / yaw_rate * (1 - std::cos(later.yaw));
  later.z = 12 / yaw_rate * std::sin(later.yaw);
  const cv::Vec2d moved = later.toEgo(s.world + s.world_velocity * h);
  EXPECT_NEAR((moved[0] - s.ego[0]) / h, s.ego_velocity[0], 0.05);
  EXPECT_NEAR((moved[1] - s.ego[1]) / h, s.ego_velocity[1], 0.05);
}

TEST(GroundFilter, MeasurementNoiseGrowsWithRangeSquaredAlongTheLineOfSight) {
  const ppd::GroundPlane road = testRoad();
  const auto sigma_z = [&](double z) {
    const auto p = road.groundToImage({0, z});
    return std::sqrt(GroundKalmanFilter::measurementCovariance(road, *p, 1.0)(1, 1));
  };
  EXPECT_NEAR(sigma_z(40) / sigma_z(10), 16.0, 0.5);
  EXPECT_NEAR(sigma_z(10), 100.0 / (1000 * 1.4), 0.005);  // Z² σ / (f h)
  const cv::Matx22d nominal = GroundKalmanFilter::nominalCovariance({0, 10}, 1.0);
  EXPECT_NEAR(std::sqrt(nominal(1, 1)), sigma_z(10), 0.005);
  // At the horizon there is no measurement.
  const cv::Matx22d above = GroundKalmanFilter::measurementCovariance(road, {640, 300}, 1.0);
  EXPECT_FALSE(std::isfinite(above(0, 0)));
  GroundKalmanFilter f;
  EXPECT_FALSE(f.correct({0, 10}, above, EgoPose()));
  EXPECT_FALSE(f.correct({0, 500}, nominal, EgoPose()));  // beyond max_range
  EXPECT_FALSE(f.initialised());
}

TEST(VisualTrackers, FollowAnObjectOverClutterEachInItsOwnWay) {
  // The object moves 3 px right and 1 px down a frame and grows 0.5 % a frame.
  for (VisualTrackerKind kind :
       {VisualTrackerKind::PartitionHistogram, VisualTrackerKind::HsvTemplate, VisualTrackerKind::MeanShift}) {
    VisualTrackerParams params;
    params.min_confidence = 0.4;  // on its own, as in the single-object evaluation
    auto tracker = makeVisualTracker(kind, params);
    cv::Rect2f truth(200, 120, 40, 100);
    ASSERT_TRUE(tracker->init(scene({cv::Rect(truth)}), {0, 0}, truth));
    cv::Rect2f box = truth;
    double overlap = 0;
    for (int k = 1; k <= 30; k++) {
      const float grow = 1.005f;
      truth = cv::Rect2f(truth.x + 3, truth.y + 1, truth.width * grow, truth.height * grow);
      const cv::Mat img = scene({cv::Rect(truth)});
      const cv::Rect r = tracker->region(box, img.size());
      cv::Rect2f found;
      double confidence = 0;
      ASSERT_TRUE(tracker->track(img(r), r.tl(), box, found, confidence)) << int(kind) << " frame " << k << " confidence " << confidence << " found " << found;
      EXPECT_GT(confidence, 0.45);
      box = found;
      overlap += boxOverlap(cv::Rect2d(box), cv::Rect2d(truth)) / 30;
    }
    EXPECT_GT(overlap, kind == VisualTrackerKind::MeanShift ? 0.4 : 0.8) << int(kind);  // the baseline drifts
  }
  // Bad input: nothing to model, nothing found.
  PartitionHistogramTracker p;
  const cv::Mat img = scene({});
  EXPECT_FALSE(p.init(img, {0, 0}, cv::Rect2f(0, 0, 0, 0)));
  EXPECT_FALSE(p.init(img, {0, 0}, cv::Rect2f(2000, 10, 40, 100)));
  cv::Rect2f found;
  double confidence = 1;
  EXPECT_FALSE(p.track(img, {0, 0}, cv::Rect2f(10, 10, 40, 100), found, confidence));
  EXPECT_TRUE(p.region(cv::Rect2f(5000, 5000, 10, 10), img.size()).empty());
}

TEST(VisualTrackers, EquationFivePrefersTheWindowFullOfObjectPixels) {
  // Partition model of a two-colour object; the likelihood of a window is
  // highest on the object and falls as the window slides off it.
  PartitionHistogramTracker p;
  const cv::Rect obj(200, 120, 40, 100);
  const cv::Mat img = scene({obj});
  ASSERT_TRUE(p.init(img, {0, 0}, cv::Rect2f(obj)));
  cv::Rect2f found;
  double confidence = 0;
  ASSERT_TRUE(p.track(img, {0, 0}, cv::Rect2f(obj) + cv::Point2f(12, -8), found, confidence));
  EXPECT_NEAR(found.x, obj.x, 2);
  EXPECT_NEAR(found.y, obj.y, 2);
  EXPECT_GT(confidence, 0.95);
  // Upside down, the halves' colours swap: each part's own histogram says no.
  cv::Mat flipped = img.clone();
  cv::flip(img(obj), flipped(obj), 0);
  EXPECT_FALSE(p.track(flipped, {0, 0}, cv::Rect2f(obj), found, confidence) && confidence > 0.8);
}

TEST(RoadUserTracker, ATrackSurvivesTenMissedDetectionsOnTheVisualTracker) {
  // Detected for 10 frames walking right; then the detector misses it for
  // 10 frames while it stands still. Only the visual tracker can follow:
  // the box filter alone coasts on to the right.
  for (bool visual : {true, false}) {
    RoadUserTrackerParams p;
    p.visual = visual;
    RoadUserTracker tracker(p);
    int id = 0;
    double overlap_in_gap = 0;
    cv::Rect2f truth(100, 120, 40, 100);
    for (int k = 0; k < 25; k++) {
      truth.x += k < 10 ? 6 : 0;
      const cv::Mat img = scene({cv::Rect(truth)});
      MatRegions frame(img);
      std::vector<Detection> d;
      if (k < 10 || k >= 20) d.push_back(pedestrian(truth.x, truth.y, truth.width, truth.height));
      const auto& report = tracker.update(k / 25.0, &d, &frame, nullptr, nullptr);
      if (k < 2) continue;
      if (k == 2) {
        ASSERT_EQ(report.size(), 1u);
        id = report[0].id;
      }
      if (k >= 10 && k < 20) {
        if (!visual) continue;
        ASSERT_EQ(report.size(), 1u) << "frame " << k;
        EXPECT_EQ(report[0].id, id);
        EXPECT_TRUE(report[0].visual);
        EXPECT_EQ(report[0].undetected, k - 9);
        overlap_in_gap += boxOverlap(cv::Rect2d(report[0].box), cv::Rect2d(truth)) / 10;
      }
      if (k >= 20 && visual) {
        ASSERT_EQ(report.size(), 1u) << "frame " << k;
        EXPECT_EQ(report[0].id, id) << "frame " << k;
      }
    }
    if (visual) {
      EXPECT_GT(overlap_in_gap, 0.6);
      EXPECT_GT(tracker.visualStats().finds, 9);
    } else {
      // Coasting on, the track is lost and a new one starts when it is seen again.
      EXPECT_GT(tracker.tracker().tracks().back().id, id);
    }
  }
}

TEST(RoadUserTracker, FramesTheDetectorSkippedAreNoMisses) {
  // ppddetect interval=3: detections on every third frame only. Tracks are
  // confirmed after three of them and reported on every frame in between.
  RoadUserTracker tracker;
  const cv::Rect2f box(300, 100, 40, 100);
  int reported = 0, id = 0;
  for (int k = 0; k < 30; k++) {
    const cv::Mat img = scene({cv::Rect(box)});
    MatRegions frame(img);
    const std::vector<Detection> d = {pedestrian(box.x, box.y, box.width, box.height)};
    const auto& report = tracker.update(k / 25.0, k % 3 == 0 ? &d : nullptr, &frame, nullptr, nullptr);
    if (k >= 6) {
      ASSERT_EQ(report.size(), 1u) << "frame " << k;
      if (!id) id = report[0].id;
      EXPECT_EQ(report[0].id, id);
      reported++;
    }
  }
  EXPECT_EQ(reported, 24);
  // And nothing comes of an empty stream, searched or not, with or without pixels.
  RoadUserTracker empty;
  const std::vector<Detection> none;
  const cv::Mat img = scene({});
  MatRegions frame(img);
  for (int k = 0; k < 50; k++) EXPECT_TRUE(empty.update(k / 25.0, k % 2 ? &none : nullptr, k % 3 ? &frame : nullptr, nullptr, nullptr).empty());
  EXPECT_TRUE(empty.tracker().tracks().empty());
}

// Frames 0-13 with the detector on the even ones (ppddetect every second
// frame), `box` detected on the even frames `seen` says yes to: the first
// frame on which `tracker` reports a track, or -1.
template <class Seen>
int firstReported(RoadUserTracker& tracker, const Detection& box, Seen seen) {
  for (int k = 0; k < 14; k++) {
    const cv::Mat img = scene({cv::Rect(box.box)});
    MatRegions frame(img);
    std::vector<Detection> d;
    if (k % 2 == 0 && seen(k)) d.push_back(box);
    if (!tracker.update(k / 30.0, k % 2 == 0 ? &d : nullptr, &frame, nullptr, nullptr).empty()) return k;
  }
  return -1;
}

TEST(RoadUserTracker, OneMissBetweenSearchesDoesNotRestartATentativeTrack) {
  // Detected on searches 0, 1, missed on search 2 (frame 4), then found on
  // every search. Carried over the miss by its visual tracker, a pedestrian
  // is confirmed by search 3's detection (three in a row, the miss in
  // between not counted); without the bridge the miss ends it and a new
  // track needs searches 3, 4 and 5 (frame 10).
  const auto oneMiss = [](int k) { return k != 4; };
  for (int bridge : {1, 0}) {
    RoadUserTrackerParams p;
    p.tentative_bridge = bridge;
    RoadUserTracker tracker(p);
    EXPECT_EQ(firstReported(tracker, pedestrian(300, 100), oneMiss), bridge ? 6 : 10) << "bridge " << bridge;
  }
  // A vehicle is not carried over: a miss ends it (HOG's part windows).
  RoadUserTracker cars;
  EXPECT_EQ(firstReported(cars, vehicle(300, 200), oneMiss), 10);
  // Two misses in a row (searches 2 and 3) end a tentative pedestrian:
  // searches 4, 5 and 6 (frames 8, 10, 12) confirm a new track.
  RoadUserTracker people;
  EXPECT_EQ(firstReported(people, pedestrian(300, 100), [](int k) { return k < 4 || k >= 8; }), 12);
}

TEST(RoadUserTracker, RoadPositionsFollowTheEgoMotion) {
  // A car parked 20 m ahead while the ego car drives towards it at 10 m/s:
  // its world position stays put, its ego-relative one closes at 10 m/s.
  const ppd::GroundPlane road = testRoad();
  RoadUserTrackerParams p;
  RoadUserTracker tracker(p);
  TrackedObject last;
  for (int k = 0; k < 30; k++) {
    const EgoPose ego = driving(10.0, k / 25.0);
    // The face seen: 2.25 m before the centre.
    const auto d = carSeenAt(road, ego.toEgo({1.0, 20.0 - 2.25}));
    ASSERT_TRUE(d.has_value());
    const std::vector<Detection> dets = {*d};
    const auto& report = tracker.update(k / 25.0, &dets, nullptr, &ego, &road);
    if (!report.empty()) last = report[0];
  }
  ASSERT_TRUE(last.has_motion);
  EXPECT_NEAR(last.motion.world[0], 1.0, 0.1);
  EXPECT_NEAR(last.motion.world[1], 20.0, 0.3);
  EXPECT_NEAR(cv::norm(last.motion.world_velocity), 0, 0.5);
  EXPECT_NEAR(last.motion.ego_velocity[1], -10, 0.5);
  EXPECT_NEAR(last.motion.ego[1], 20.0 - 10.0 * 29 / 25.0, 0.3);
}

TEST(RoadUserTracker, ANearCarCalledATruckKeepsACarsFootprint) {
  // COCO detectors call a near car a truck. A 1.5 m tall box standing 10 m
  // ahead is a car whatever the label, so its centre is half a car (2.25 m)
  // behind the face seen, not half a truck (4.5 m); a 3.2 m tall one stays
  // a truck.
  const ppd::GroundPlane road = testRoad();
  for (const double height : {1.5, 3.2}) {
    RoadUserTracker tracker;
    TrackedObject last;
    const double face = 10.0;
    for (int k = 0; k < 20; k++) {
      EgoPose ego;
      const auto bottom = road.groundToImage({0.0, face});
      ASSERT_TRUE(bottom.has_value());
      const double h = height * 1000 / face;
      Detection d;
      d.object_class = ObjectClass::Vehicle;
      d.vehicle_type = ppd::det::VehicleType::Truck;
      d.score = 0.9f;
      d.box = cv::Rect2f(float(bottom->x - 0.9 * 1000 / face), float(bottom->y - h), float(1.8 * 1000 / face), float(h));
      d.has_ground = true;
      d.ground = {0.0, face};
      const std::vector<Detection> dets = {d};
      const auto& report = tracker.update(k / 30.0, &dets, nullptr, &ego, &road);
      if (!report.empty()) last = report[0];
    }
    ASSERT_TRUE(last.has_motion);
    if (height < 2) {
      EXPECT_EQ(last.vehicle_type, ppd::det::VehicleType::Car);
      EXPECT_NEAR(last.motion.world[1], face + 2.25, 0.1);
    } else {
      EXPECT_EQ(last.vehicle_type, ppd::det::VehicleType::Truck);
      EXPECT_NEAR(last.motion.world[1], face + 4.5, 0.1);
    }
  }
}

TEST(RoadUserTracker, ACarOvertakenGoesOnOutOfThePictureThenEnds) {
  // The ego car at 15 m/s passes a car parked in the next lane 3.5 m to the
  // right, 30 m ahead. The camera sees it until its box leaves the 1280x720
  // picture; then the track is still reported, with an empty box, from its
  // road filter (beside and behind the ego car, where the events need it),
  // until `coast_out_of_view` after its last detection.
  const ppd::GroundPlane road = testRoad();
  RoadUserTrackerParams p;
  p.tracker.coast_out_of_view = 1.5;
  RoadUserTracker tracker(p);
  tracker.setFrameSize({1280, 720});
  const cv::Rect2f picture(0, 0, 1280, 720);
  double last_detected = -1, last_reported = -1, min_ego_z = 1e9;
  int id = 0, boxes_after = 0;
  for (int k = 0; k < 150; k++) {
    const double t = k / 30.0;
    const EgoPose ego = driving(15.0, t);
    const cv::Vec2d rear = ego.toEgo({3.5, 30.0 - 2.25});
    std::vector<Detection> dets;
    const auto d = carSeenAt(road, rear);
    // The detector finds it while most of it is in the picture.
    if (d && rear[1] > 1.5 && (d->box & picture).area() > 0.7f * d->box.area()) {
      dets.push_back(*d);
      last_detected = t;
    }
    const auto& report = tracker.update(t, &dets, nullptr, &ego, &road);
    for (const TrackedObject& o : report) {
      if (!id) id = o.id;
      EXPECT_EQ(o.id, id);  // one car, one track
      last_reported = t;
      if (o.out_of_view) {
        EXPECT_TRUE(o.box.empty());
        EXPECT_EQ(o.state, TrackState::Lost);
        ASSERT_TRUE(o.has_motion);
        min_ego_z = std::min(min_ego_z, o.motion.ego[1]);
        EXPECT_NEAR(o.motion.world[0], 3.5, 0.5);  // it stays where it is parked
      } else if (t > last_detected) {
        boxes_after++;
      }
    }
  }
  ASSERT_GT(last_detected, 0.5);
  EXPECT_LE(boxes_after, p.tracker.report_lost);
  // Reported until 1.5 s after the last detection, and no longer.
  EXPECT_NEAR(last_reported, last_detected + 1.5, 2 / 30.0);
  // By then the car is behind the ego car (centre 30 m ahead at t = 0).
  EXPECT_LT(min_ego_z, 0.0);
}

TEST(RoadUserTracker, ACarWePassThatTheDetectorLosesNearStillGoesOnOutOfThePicture) {
  // The ego car at 15 m/s passes a car doing 8 m/s in the next lane, 3.5 m
  // to the right, 30 m ahead. The detector loses it once its box is 150 px
  // tall (10 m ahead, wholly in the picture), as HOG loses the rendered
  // overtakes' cars. Its road filter carries it out of the picture at the
  // side in about 20 frames, before a lost track is given up; from there it
  // is reported out of view, beside and behind the ego car, where the
  // overtake is seen to end. Its last boxes drift towards our lane (cut by
  // the detector's window), but out of sight it keeps to its own.
  const ppd::GroundPlane road = testRoad();
  RoadUserTrackerParams p;
  RoadUserTracker tracker(p);
  tracker.setFrameSize({1280, 720});
  const cv::Rect2f picture(0, 0, 1280, 720);
  double last_detected = -1, min_ego_z = 1e9, lost_z = 0, nearest_across = 1e9;
  int id = 0, out_of_view = 0;
  for (int k = 0; k < 150; k++) {
    const double t = k / 30.0;
    const EgoPose ego = driving(15.0, t);
    cv::Vec2d rear = ego.toEgo({3.5, 30.0 - 2.25 + 8.0 * t});
    if (rear[1] < 11) rear[0] -= 0.2 * (11 - rear[1]);  // 1.4 m/s towards us
    std::vector<Detection> dets;
    const auto d = carSeenAt(road, rear);
    if (d && d->box.height < 150 && (d->box & picture).area() == d->box.area()) {
      dets.push_back(*d);
      last_detected = t;
      lost_z = rear[1];
    }
    const auto& report = tracker.update(t, &dets, nullptr, &ego, &road);
    for (const TrackedObject& o : report) {
      if (!id) id = o.id;
      EXPECT_EQ(o.id, id);  // one car, one track
      if (!o.out_of_view) continue;
      out_of_view++;
      ASSERT_TRUE(o.has_motion);
      min_ego_z = std::min(min_ego_z, o.motion.ego[1]);
      nearest_across = std::min(nearest_across, o.motion.ego[0]);
    }
  }
  ASSERT_GT(last_detected, 0.5);
  EXPECT_GT(lost_z, 9.0);  // lost in the picture, well ahead
  EXPECT_GT(out_of_view, 30);
  EXPECT_LT(min_ego_z, 0.0);  // carried beside and behind us
  EXPECT_GT(nearest_across, 1.75);  // and never into our lane
}

TEST(RoadUserTracker, TwoFiguresCrossingKeepTheirIdentitiesWithTheVisualTrackers) {
  // A walks right, B left, 6 px a frame, crossing at frame 20; B is hidden
  // behind A (drawn last) and not detected for frames 17-23. The visual
  // trackers run on B meanwhile: they must not put B's track on A.
  RoadUserTracker tracker;
  int id_a = 0, id_b = 0;
  for (int k = 0; k < 40; k++) {
    const cv::Rect a(180 + 6 * k, 120, 40, 100), b(420 - 6 * k, 124, 40, 100);
    cv::Mat img = scene({b});
    img(a).setTo(cv::Scalar(40, 200, 40));  // A: one green figure over B
    img(cv::Rect(a.x, a.y, a.width, a.height / 2)).setTo(cv::Scalar(200, 200, 40));
    MatRegions frame(img);
    std::vector<Detection> d = {pedestrian(float(a.x), float(a.y)), pedestrian(float(b.x), float(b.y))};
    const bool hidden = k >= 17 && k <= 23;
    if (hidden) d.pop_back();
    const auto& report = tracker.update(k / 25.0, &d, &frame, nullptr, nullptr);
    if (k < 3) continue;
    const int ra = idOn(report, 0), rb = hidden ? -1 : idOn(report, 1);
    if (k == 3) id_a = ra, id_b = rb;
    ASSERT_EQ(ra, id_a) << "frame " << k;
    if (!hidden) {
      ASSERT_EQ(rb, id_b) << "frame " << k;
    }
    // While B is hidden, its track (when reported) stays where B is, not
    // dragged along with A.
    for (const TrackedObject& o : report) {
      if (o.id != id_b || !hidden) continue;
      EXPECT_LT(std::abs(o.box.x - b.x), 15) << "frame " << k;
    }
  }
  EXPECT_NE(id_a, 0);
  EXPECT_NE(id_b, 0);
  EXPECT_NE(id_a, id_b);
}

TEST(Tracker, AVehicleKeepsTheTypeMostDetectionsGaveIt) {
  // Near the camera a detector calls the car a truck now and then; the
  // type, which sets the footprint the road point is moved by, holds.
  TrackerParams p;
  p.min_hits = 1;
  MultiObjectTracker tracker(p);
  for (int k = 0; k < 8; k++) {
    Detection d = pedestrian(100 + 2.0f * k, 100, 120, 90);
    d.object_class = ObjectClass::Vehicle;
    d.vehicle_type = k == 5 || k == 6 ? ppd::det::VehicleType::Truck : ppd::det::VehicleType::Car;
    const auto& report = tracker.update(k / 25.0, {d});
    ASSERT_EQ(report.size(), 1u);
    EXPECT_EQ(report[0].vehicle_type, ppd::det::VehicleType::Car) << "frame " << k;
  }
}

TEST(Tracker, TheGroundFilterTakesTheTrackersParameters) {
  // max_range 5 m: a road point 10 m ahead is not used, so no motion state.
  TrackerParams p;
  p.min_hits = 1;
  p.ground.max_range = 5;
  MultiObjectTracker tracker(p);
  Detection d = pedestrian(100, 100);
  d.has_ground = true;
  d.ground = {0, 10};
  const auto& report = tracker.update(0, {d});
  ASSERT_EQ(report.size(), 1u);
  EXPECT_FALSE(report[0].has_motion);
  d.ground = {0, 4};
  EXPECT_TRUE(tracker.update(0.04, {d})[0].has_motion);
}

TEST(RoadUserTracker, ACarOvertakingUsMissedForHalfASecondKeepsItsId) {
  // The ego car at 10 m/s; a car in the left lane at 18 m/s, its rear face
  // 4 m ahead at t = 0, pulling away. Close by, its box shrinks and slides
  // towards the middle of the picture so fast that the box filter's linear
  // prediction has drifted off it after 12 missed frames; its road filter
  // has not. The same car comes back under its own id; with
  // re-acquisition off it would be a new track. A car seen 4 m further
  // across than that, in no lane the track could have reached, is another.
  const ppd::GroundPlane road = testRoad();

  for (const double reacquire : {3.0, 0.0}) {
    for (const double lateral_after : {-3.5, 0.5}) {
      TrackerParams p;
      p.reacquire_sigmas = reacquire;
      RoadUserTrackerParams rp;
      rp.tracker = p;
      RoadUserTracker tracker(rp);
      tracker.setFrameSize({1280, 720});
      int first_id = 0, later_id = 0;
      for (int k = 0; k < 45; k++) {
        const double t = k / 30.0;
        const EgoPose ego = driving(10.0, t);
        std::vector<Detection> dets;
        const bool missed = k >= 15 && k < 27;
        if (auto d = carSeenAt(road, ego.toEgo({k < 15 ? -3.5 : lateral_after, 4.0 + 18.0 * t})); d && !missed) {
          d->box &= cv::Rect2f(0, 0, 1280, 720);
          dets.push_back(*d);
        }
        const auto& report = tracker.update(t, &dets, nullptr, &ego, &road);
        const int id = idOn(report, 0);
        if (k == 14) first_id = id;
        if (k >= 30 && id) later_id = id;
      }
      ASSERT_NE(first_id, 0);
      ASSERT_NE(later_id, 0) << "re-acquire " << reacquire;
      if (reacquire > 0 && lateral_after == -3.5) {
        EXPECT_EQ(later_id, first_id);
      } else {
        EXPECT_NE(later_id, first_id) << "re-acquire " << reacquire << ", lateral " << lateral_after;
      }
    }
  }
}

// Issue 24 (real footage): HOG's square window sees a wide car as two halves
// and a window a scale up around it; each started a track of its own.
TEST(Tracker, APartOfATrackedCarOrABoxAroundItStartsNoTrack) {
  for (const bool rule : {true, false}) {
    TrackerParams p;
    if (!rule) p.birth_overlap = p.duplicate_overlap = 0;
    MultiObjectTracker tracker(p);
    for (int k = 0; k < 3; k++) tracker.update(k / 25.0, {vehicle(200 + k, 300)});
    ASSERT_EQ(tracker.tracks().size(), 1u);
    const int id = tracker.tracks()[0].id;
    for (int k = 3; k < 20; k++) {
      const float x = 200.0f + k;
      std::vector<Detection> d = {vehicle(x, 300), vehicle(x + 2, 304, 62, 60, 0.9f),  // its left part
                                  vehicle(x - 20, 270, 160, 140, 0.7f)};              // a window around it
      if (k % 2) d.push_back(vehicle(x + 60, 302, 60, 56, 0.8f));  // its right half, beside the left part
      tracker.update(k / 25.0, d);
    }
    if (rule) {
      ASSERT_EQ(tracker.tracks().size(), 1u);
      EXPECT_EQ(tracker.tracks()[0].id, id);
      EXPECT_EQ(tracker.tracks()[0].state, TrackState::Confirmed);
    } else {
      EXPECT_GT(tracker.tracks().size(), 1u) << "without the rule the parts start tracks";
    }
  }
}

// A car seen aside draws a window on its flank beside the one on its rear
// (test_video: the white car's rear 130 px tall, a window on its far wheel
// 56-65 px tall sharing a few columns). The flank, 0.8 m tall where it
// stands, 5 m farther on, is part of the car: no track of its own. A whole
// car (1.5 m tall) 12 m farther on in the same columns is another car and
// gets one; with the rule off, so does the flank.
TEST(Tracker, AWindowOnACarsFlankStartsNoTrackACarBesideItDoes) {
  const ppd::GroundPlane road = testRoad();
  struct Case {
    double height_m, range, aside;
    std::size_t tracks;
  };
  for (const Case c : {Case{0.8, 23, 0.7, 1}, Case{1.5, 30, 0.7, 2}, Case{0.8, 23, 0.0, 2}}) {
    TrackerParams p;
    p.part_aside_height = c.aside;
    MultiObjectTracker tracker(p);
    tracker.setFrameSize({1280, 720});
    for (int k = 0; k < 20; k++) {
      const double t = k / 25.0;
      const EgoPose ego = driving(20.0, t);
      tracker.setGeometry(&ego, &road);
      const auto rear = carSeenAt(road, {7.0, 18.0});
      ASSERT_TRUE(rear);
      std::vector<Detection> d = {*rear};
      if (k >= 3) {
        // Its bottom farther on and 1 m nearer the lane's middle, its right
        // edge 10 px into the rear's box.
        const cv::Vec2d ground(6.0, c.range);
        const auto bottom = road.groundToImage({ground[0], ground[1]});
        ASSERT_TRUE(bottom);
        const float h = float(c.height_m * 1000 / ground[1]);
        Detection flank = *rear;
        flank.score = 0.9f;
        flank.box = cv::Rect2f(rear->box.x + 10 - 1.1f * h, float(bottom->y) - h, 1.1f * h, h);
        flank.ground = {ground[0], ground[1]};
        d.push_back(flank);
      }
      tracker.update(t, d);
    }
    std::size_t confirmed = 0;
    for (const Track& t : tracker.tracks()) confirmed += t.state == TrackState::Confirmed;
    EXPECT_EQ(confirmed, c.tracks) << c.height_m << " m tall " << c.range << " m ahead, rule " << c.aside;
  }
}

// Another car beside the tracked one, a lane over (a car's width apart), or
// a far car seen past a near one: other objects, their own tracks.
TEST(Tracker, ACarInTheNextLaneOrFarBehindStartsItsOwnTrack) {
  TrackerParams p;
  MultiObjectTracker tracker(p);
  for (int k = 0; k < 3; k++) tracker.update(k / 25.0, {vehicle(200, 300)});
  for (int k = 3; k < 8; k++)
    tracker.update(k / 25.0, {vehicle(200, 300), vehicle(440, 300), vehicle(230, 290, 30, 18, 0.9f)});
  EXPECT_EQ(tracker.tracks().size(), 3u);
  for (const Track& t : tracker.tracks()) EXPECT_EQ(t.state, TrackState::Confirmed) << t.id;
}

// Two tracks that come onto one car (a second track started where the
// first had a gap, then both fed by the car's boxes): the one detected less
// is never confirmed, or removed after duplicate_frames.
TEST(Tracker, ASecondTrackOnOneCarDoesNotLast) {
  TrackerParams p;
  p.min_hits = 1;
  MultiObjectTracker tracker(p);
  for (int k = 0; k < 10; k++) tracker.update(k / 25.0, {vehicle(200, 300)});
  const int id = tracker.tracks()[0].id;
  // A second car 200 px right, then its boxes slide onto the first car.
  for (int k = 10; k < 14; k++) tracker.update(k / 25.0, {vehicle(200, 300), vehicle(400, 300)});
  ASSERT_EQ(tracker.tracks().size(), 2u);
  int frames_both = 0;
  for (int k = 14; k < 40; k++) {
    const float x = std::max(205.0f, 400.0f - 40.0f * (k - 13));
    tracker.update(k / 25.0, {vehicle(200, 300), vehicle(x, 302)});
    if (tracker.tracks().size() == 2 && x < 240) frames_both++;
  }
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].id, id);
  EXPECT_LE(frames_both, p.duplicate_frames + 1);
}

// A false alarm that repeats for a few frames (HOG on a barrier) is
// confirmed, then hit now and then; it goes once detected on under half of
// the frames. A car detected throughout and then hidden for half a second
// keeps its id.
TEST(Tracker, ASporadicFalseAlarmGoesAnOccludedCarStays) {
  for (const float ratio : {0.5f, 0.0f}) {
    TrackerParams p;
    p.min_hit_ratio = ratio;
    MultiObjectTracker tracker(p);
    int alarm = 0, car = 0;
    bool alarm_alive_late = false;
    for (int k = 0; k < 60; k++) {
      std::vector<Detection> d;
      if (k < 3 || k % 4 == 0) d.push_back(vehicle(600, 300, 80, 75, 0.9f));  // the false alarm
      if (k < 30 || k >= 42) d.push_back(vehicle(100 + k, 320));              // the car, hidden 12 frames
      const auto& report = tracker.update(k / 25.0, d);
      for (const TrackedObject& o : report) {
        if (o.box.x > 400 && !alarm) alarm = o.id;
        if (o.box.x < 400 && !car) car = o.id;
        if (k >= 44 && o.box.x < 400 && !o.predicted) {
          EXPECT_EQ(o.id, car) << "frame " << k;
        }
      }
      if (k >= 30)
        for (const Track& t : tracker.tracks()) alarm_alive_late = alarm_alive_late || t.id == alarm;
    }
    EXPECT_NE(alarm, 0) << "three in a row confirm it";
    EXPECT_NE(car, 0);
    if (ratio > 0) {
      EXPECT_FALSE(alarm_alive_late) << "detected on a quarter of the frames, it is gone";
    } else {
      EXPECT_TRUE(alarm_alive_late) << "without the rule it lives on its sporadic hits";
    }
  }
}

// A false alarm that comes back for ten frames in a row with weak scores
// (HOG on a barrier: 0.6-0.75) is never confirmed while confirm_score asks
// for 0.9 on average; a car scoring 0.97 is confirmed after min_hits as
// before, and one scoring 0.85 two frames later. Without the rule the alarm
// is confirmed too.
TEST(Tracker, AWeakRepeatedFalseAlarmIsNeverConfirmed) {
  for (const float confirm : {0.9f, 0.0f}) {
    TrackerParams p;
    p.min_hits = 4;
    p.birth_score = 0.5f;  // ppdtrack's, for HOG
    p.confirm_score = confirm;
    MultiObjectTracker tracker(p);
    int first_alarm = -1, first_strong = -1, first_fair = -1;
    for (int k = 0; k < 25; k++) {
      std::vector<Detection> d = {vehicle(500, 300, 90, 84, 0.97f), vehicle(900, 300, 90, 84, 0.85f)};
      if (k < 10) d.push_back(vehicle(100, 300, 90, 84, k % 2 ? 0.6f : 0.75f));
      const auto& report = tracker.update(k / 25.0, d);
      for (const TrackedObject& o : report) {
        int& first = o.box.x < 300 ? first_alarm : o.box.x < 700 ? first_strong : first_fair;
        if (first < 0) first = k;
      }
    }
    EXPECT_EQ(first_strong, p.min_hits - 1) << "confirm_score " << confirm;
    if (confirm > 0) {
      EXPECT_EQ(first_alarm, -1) << "ten weak hits in a row (log-odds 7.5 of 8.8) are not a car";
      // 4 x logit(0.9) = 8.79 needs 6 of logit(0.85) = 1.73.
      EXPECT_EQ(first_fair, 5);
    } else {
      EXPECT_EQ(first_alarm, p.min_hits - 1);
      EXPECT_EQ(first_fair, p.min_hits - 1);
    }
  }
}

// A detection in a single frame never becomes a reported track.
TEST(Tracker, ASingleFrameFalseAlarmIsNeverConfirmed) {
  MultiObjectTracker tracker{TrackerParams()};
  for (int k = 0; k < 20; k++) {
    std::vector<Detection> d;
    if (k == 5) d.push_back(vehicle(300, 300, 80, 75, 0.99f));
    EXPECT_TRUE(tracker.update(k / 25.0, d).empty()) << "frame " << k;
  }
}

// Issue 24, solidWhiteRight: a grey sedan in the next lane beside a red SUV
// 6 m farther on; their HOG boxes have about one height and touch on about
// one row, as a car's two halves would. The road says two cars: both keep
// their tracks. Without the road test the nearer one goes as the other's
// half.
TEST(Tracker, TwoCarsSideBySideAtDifferentRangesKeepTheirTracks) {
  for (const double sigmas : {3.5, 0.0}) {
    TrackerParams p;
    p.part_road_sigmas = sigmas;
    MultiObjectTracker tracker(p);
    auto car = [](float x, float y, float w, float h, double gx, double gz) {
      Detection d = vehicle(x, y, w, h, 0.9f);
      d.has_ground = true;
      d.ground = {gx, gz};
      return d;
    };
    std::set<int> ids;
    for (int k = 0; k < 40; k++) {
      // The sedan detected from the start, the SUV from frame 10 on.
      std::vector<Detection> d = {car(200, 300, 60, 56, -5.4, 18.0)};
      if (k >= 10) d.push_back(car(262, 290, 58, 55, -5.7, 24.5));
      for (const TrackedObject& o : tracker.update(k / 25.0, d))
        if (k == 39) ids.insert(o.id);
    }
    if (sigmas > 0) {
      EXPECT_EQ(ids.size(), 2u) << "both cars tracked at the end";
    } else {
      EXPECT_EQ(ids.size(), 1u) << "without the road test one is taken for the other's half";
    }
  }
}

// A tentative track whose box grows onto a car another track has, on the
// very frame it has its min_hits detections (a HOG window a scale up beside
// the track on a car's half): never confirmed, so its id is never reported,
// and removed after duplicate_frames.
TEST(Tracker, ATrackComingOntoAnothersCarIsNotConfirmedThatFrame) {
  TrackerParams p;
  p.min_hits = 4;
  MultiObjectTracker tracker(p);
  std::set<int> reported;
  for (int k = 0; k < 30; k++) {
    std::vector<Detection> d = {vehicle(200, 300, 60, 56)};
    if (k >= 10 && k < 13) d.push_back(vehicle(272, 300, 60, 56, 0.9f));  // a gap apart
    if (k >= 13) d.push_back(vehicle(240, 262, 100, 94, 0.9f));           // grown, onto the car's box
    for (const TrackedObject& o : tracker.update(k / 25.0, d)) reported.insert(o.id);
  }
  EXPECT_EQ(reported.size(), 1u);
  EXPECT_EQ(tracker.tracks().size(), 1u);
}

// A car tracked on every frame for 20 frames, 15 m ahead, then boxed on the
// next 10 frames only by `later_x`, 60x56, whose road point is 0.75 m across
// from the filter's: the frames on which the car's track took that box.
namespace {
int framesTheCarKeepsItsIdByABox(const TrackerParams& p, float later_x) {
  MultiObjectTracker tracker(p);
  auto box = [](float x, float w, float h, double gx) {
    Detection d = vehicle(x, 400 - h, w, h, 0.9f);
    d.has_ground = true;
    d.ground = {gx, 15.0};
    return d;
  };
  int first = 0, frames_kept = 0;
  for (int k = 0; k < 30; k++) {
    const std::vector<Detection> d = {k < 20 ? box(600, 160, 80, 0.0) : box(later_x, 60, 56, -0.75)};
    for (const TrackedObject& o : tracker.update(k / 25.0, d)) {
      if (k == 19) first = o.id;
      if (k >= 20 && !o.predicted && o.id == first) frames_kept++;
    }
  }
  EXPECT_NE(first, 0);
  return frames_kept;
}
}  // namespace

// Issue 24, udacity-project-small2: a car tracked on every frame, then
// boxed by its left half only (HOG's square window on a car seen aside),
// whose box overlaps the predicted one too little and whose road point is
// 0.75 m across from the filter's: many standard deviations of a road
// point 15 m ahead, within a car's width. The established track takes it
// at once and keeps its id on every frame; with the widening off the car
// goes unreported (a new track on it is a duplicate of the lost one) until
// the lost track's road gate has grown enough.
TEST(Tracker, AnEstablishedCarFoundAgainByItsHalfKeepsItsId) {
  TrackerParams p;
  p.min_hits = 4;
  EXPECT_EQ(framesTheCarKeepsItsIdByABox(p, 600), 10);
  p.reacquire_established_ratio = 0;
  EXPECT_LT(framesTheCarKeepsItsIdByABox(p, 600), 10);
}

// ... but not by a box of its height in other columns of the picture: the
// widened road gate is for a part of the car (test_video: the white car's
// track, its road filter misled by a growing box, took a HOG box on the
// empty lane 450 px to its left and reported a cut-in). The same road point
// as the half above, the box 240 px left of the car's; with the columns'
// rule off (any gap touches) the track takes it.
TEST(Tracker, AnEstablishedCarIsNotFoundAgainInOtherColumns) {
  TrackerParams p;
  p.min_hits = 4;
  EXPECT_EQ(framesTheCarKeepsItsIdByABox(p, 300), 0);
  p.part_gap = 100;
  EXPECT_EQ(framesTheCarKeepsItsIdByABox(p, 300), 10);
}

// Issue 24, KITTI 00: HOG windows at other scale steps, or the next parked
// car farther on, overlap a track's box enough to be matched while their
// road points are far off the track's range (the road term in standard
// deviations is weak 20 m ahead, where a bottom row's 4 % noise is metres):
// the track read a car closing at 5 m/s, or a wall of road coming at us. A
// car kept 14 m ahead for two seconds, then no longer detected, and a window
// of about its box whose bottom row is on the road 21 m ahead: with the
// range gate the track does not take it (a new track starts on it); with it
// off the track jumps half again as far in one frame.
TEST(Tracker, ATrackDoesNotJumpAlongTheLineOfSight) {
  const ppd::GroundPlane road = testRoad();
  for (const double gate : {1.5, 0.0}) {
    TrackerParams p;
    p.max_range_ratio = gate;
    MultiObjectTracker tracker(p);
    tracker.setFrameSize({1280, 720});
    int first = 0, jumped = -1;
    for (int k = 0; k < 24; k++) {
      const double t = k / 10.0;
      const EgoPose ego = driving(10.0, t);
      tracker.setGeometry(&ego, &road);
      const auto d = carSeenAt(road, {0.0, k < 20 ? 14.0 : 21.0});
      ASSERT_TRUE(d);
      const auto& report = tracker.update(t, {*d});
      if (k == 19) first = idOn(report, 0);
      if (k == 20) jumped = idOn(report, 0);
    }
    ASSERT_NE(first, 0);
    if (gate > 0) {
      EXPECT_NE(jumped, first) << "the window 21 m ahead is not the car 14 m ahead";
    } else {
      EXPECT_EQ(jumped, first) << "without the gate the overlap and the road term let it pass";
    }
  }
}

// --- flat on the road or upright -------------------------------------------

// A road with a random texture and, optionally, an upright textured board
// `board_z` m ahead of the camera, 1.8 m wide and `board_height` tall (1.2
// m: a low thing the flatness test judges; a car's 1.4 m reaches the
// horizon, and is not judged), filmed by a 60° 640x360 camera 1.4 m up,
// level. Ray-cast per pixel.
namespace {
struct Scene {
  double board_height = 1.2;
  ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(640, 360, 60);
  ppd::CameraMount mount{1.4, 0.0};
  cv::Mat road_texture, board_texture;
  Scene() {
    cv::RNG rng(7);
    // 10 cm texels, blurred over about 30 cm: a pixel 12 m ahead spans 19
    // cm of road in depth, and a finer texture aliases.
    road_texture.create(400, 400, CV_8UC1);
    rng.fill(road_texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(road_texture, road_texture, cv::Size(13, 13), 3.0);
    cv::normalize(road_texture, road_texture, 30, 220, cv::NORM_MINMAX);
    board_texture.create(150, 180, CV_8UC1);
    rng.fill(board_texture, cv::RNG::UNIFORM, 20, 230);
    cv::GaussianBlur(board_texture, board_texture, cv::Size(5, 5), 1.2);
  }
  ppd::GroundPlane road() const { return ppd::GroundPlane(k, mount); }
  // The camera `travelled` m along the road; the board at `board_z` m
  // ahead of the camera (0: none).
  cv::Mat frame(double travelled, double board_z) const {
    cv::Mat img(k.height, k.width, CV_8UC1, cv::Scalar(128));
    for (int v = 0; v < k.height; v++)
      for (int u = 0; u < k.width; u++) {
        const double dx = (u + 0.5 - k.cx) / k.fx, dy = (v + 0.5 - k.cy) / k.fy;
        if (board_z > 0) {
          const double x = board_z * dx, y = board_z * dy;  // y down, the road at +1.4
          if (std::abs(x) < 0.9 && y < mount.height && y > mount.height - board_height) {
            img.at<uchar>(v, u) = board_texture.at<uchar>(int((mount.height - y) * 100), int((x + 0.9) * 100));
            continue;
          }
        }
        if (dy <= 0) continue;
        const double t = mount.height / dy;  // range along the road
        const double gx = t * dx, gz = t + travelled;
        const int tx = int(std::floor(gx * 10 + 200)), tz = int(std::floor(gz * 10)) % 400;
        if (tx < 0 || tx >= 400) continue;
        img.at<uchar>(v, u) = road_texture.at<uchar>(tz, tx);
      }
    return img;
  }
  // A HOG window (0.936 as tall as wide) on the road, its bottom `z` m
  // ahead, reaching 60 % of the way up to the horizon (KITTI 00's false
  // near collision: rows 146 to 54 under the horizon).
  cv::Rect2f roadWindow(double z, double x = 0) const {
    const double bottom = k.fy * mount.height / z, h = 0.6 * bottom, w = h / 0.936;
    const double u = k.cx + k.fx * x / z;
    return cv::Rect2f(float(u - w / 2), float(k.cy + bottom - h), float(w), float(h));
  }
  cv::Rect2f boardBox(double z) const {
    const double f = k.fx / z;
    return cv::Rect2f(float(k.cx - 0.9 * f), float(k.cy + (mount.height - board_height) * f), float(1.8 * f),
                      float(board_height * f));
  }
};

GreyCrop whole(const cv::Mat& img) { return GreyCrop{img, cv::Point(0, 0)}; }

Flatness judge(const Scene& s, const cv::Mat& a, const cv::Rect2f& box_a, double travelled_a, const cv::Mat& b,
               const cv::Rect2f& box_b, double travelled_b) {
  EgoPose pa, pb;
  pa.z = travelled_a;
  pb.z = travelled_b;
  const auto motion = roadMotion(s.road(), pa, s.road(), pb);
  EXPECT_TRUE(motion.has_value());
  return judgeFlatness(whole(a), box_a, whole(b), box_b, *motion, s.road());
}
}  // namespace

// A window on the road 12 m ahead, the ego 2 m on: its pixels move as
// the road does. A low board standing 12 m ahead: they scale about its
// foot. The same board driving with us: they stay with the box. At a
// standstill nothing can be told, nor about a box as tall as a car.
TEST(Flatness, TellsAPatchOfRoadFromAnUprightObject) {
  const Scene s;
  const cv::Mat road0 = s.frame(0, 0), road1 = s.frame(2.0, 0);
  // The detector's window sits on the same patch of asphalt as the car nears it.
  const cv::Rect2f patch0 = s.roadWindow(12.0), patch1 = s.roadWindow(10.0);
  EXPECT_EQ(judge(s, road0, patch0, 0, road1, patch1, 2.0), Flatness::Flat);
  // A window that hops to another patch of the same size is flat too.
  EXPECT_EQ(judge(s, road0, patch0, 0, s.frame(3.0, 0), patch0, 3.0), Flatness::Flat);

  const cv::Mat parked0 = s.frame(0, 12.0), parked1 = s.frame(2.0, 10.0);
  EXPECT_EQ(judge(s, parked0, s.boardBox(12.0), 0, parked1, s.boardBox(10.0), 2.0), Flatness::Upright);

  const cv::Mat with_us0 = s.frame(0, 12.0), with_us1 = s.frame(2.0, 12.0);
  EXPECT_EQ(judge(s, with_us0, s.boardBox(12.0), 0, with_us1, s.boardBox(12.0), 2.0), Flatness::Upright);

  // A car as tall as the camera is high: its box's top on the horizon, where
  // the road barely moves either; not judged.
  Scene tall;
  tall.board_height = 1.35;
  EXPECT_EQ(judge(tall, tall.frame(0, 12.0), tall.boardBox(12.0), 0, tall.frame(2.0, 12.0), tall.boardBox(12.0), 2.0),
            Flatness::Unknown);

  EXPECT_EQ(judge(s, road0, patch0, 0, road0, patch0, 0), Flatness::Unknown) << "no parallax at a standstill";
  const cv::Mat grey(360, 640, CV_8UC1, cv::Scalar(90));
  EXPECT_EQ(judge(s, grey, patch0, 0, grey, patch1, 2.0), Flatness::Unknown) << "no texture";
}

// Through the tracker: detections on a patch of road frame after frame make
// at most one track, no longer reported once the car has come 5 m nearer
// (a small window far off takes that long to tell), and no new ones; a
// parked car's make one track that stays.
TEST(Flatness, ATrackOnThePavementIsSuppressedACarStays) {
  const Scene s;
  const ppd::GroundPlane road = s.road();
  for (const bool board : {false, true}) {
    RoadUserTrackerParams p;
    p.tracker.birth_score = 0.5f;
    RoadUserTracker tracker(p);
    std::set<int> ids;
    int reported = 0, reported_late = 0;
    for (int k = 0; k < 20; k++) {
      const double travelled = 0.4 * k, ahead = 16.0 - travelled;
      cv::Mat grey = s.frame(travelled, board ? ahead : 0);
      cv::Mat bgr;
      cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
      MatRegions frame(bgr);
      Detection d;
      d.object_class = ObjectClass::Vehicle;
      d.vehicle_type = ppd::det::VehicleType::Car;
      d.score = 0.95f;
      d.box = board ? s.boardBox(ahead) : s.roadWindow(ahead);
      d.has_ground = true;
      d.ground = cv::Point2d(0, ahead);
      EgoPose ego;
      ego.z = travelled;
      ego.speed = 10;
      const std::vector<Detection> detections{d};
      for (const TrackedObject& o : tracker.update(k * 0.04, &detections, &frame, &ego, &road)) {
        ids.insert(o.id);
        reported++;
        reported_late += k >= 15;
      }
    }
    const VisualStats& v = tracker.visualStats();
    if (board) {
      EXPECT_EQ(ids.size(), 1u);
      EXPECT_EQ(reported, 20 - p.tracker.min_hits + 1);
      EXPECT_EQ(v.flat_suppressed, 0);
      EXPECT_GT(v.upright, 5);
    } else {
      EXPECT_LE(ids.size(), 1u) << "the pavement's detections start no second track";
      EXPECT_EQ(reported_late, 0);
      EXPECT_EQ(v.flat_suppressed, 1);
      EXPECT_EQ(v.upright, 0);
    }
  }
}
