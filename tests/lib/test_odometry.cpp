// Visual odometry on real frames (KITTI), and the KITTI metric itself.
#include "ppd/odometry/ego_motion.hpp"
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"
#include "ppd/odometry/visual_odometry.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"

#include "rendered_odometry.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>

using ppd::test::sharedData;
using ppd::test::sourceRoot;

namespace {

// A straight 1 m/frame drive with a gentle left turn, as KITTI poses.
std::vector<ppd::odo::KittiPose> synthetic(double scale) {
  std::vector<ppd::odo::KittiPose> out;
  double x = 0, z = 0, yaw = 0;
  for (int i = 0; i < 200; i++) {
    ppd::odo::KittiPose p = ppd::odo::KittiPose::eye();
    p(0, 0) = std::cos(yaw);
    p(0, 2) = std::sin(yaw);
    p(2, 0) = -std::sin(yaw);
    p(2, 2) = std::cos(yaw);
    p(0, 3) = x * scale;
    p(2, 3) = z * scale;
    out.push_back(p);
    yaw -= 0.002;
    x += std::sin(yaw);
    z += std::cos(yaw);
  }
  return out;
}

}  // namespace

TEST(KittiMetric, ZeroForTheTruthAndTheScaleErrorForAScaledCopy) {
  const auto truth = synthetic(1.0);
  for (const auto& e : ppd::odo::kittiErrors(truth, truth, {10, 50, 100})) {
    EXPECT_LT(e.translation, 1e-12);
    EXPECT_LT(e.rotation, 1e-12);
    EXPECT_GT(e.segments, 5);
  }
  // 10 % too far: a 10 % error, over the devkit's segments, which end at the
  // first frame beyond L (so a little longer than L with 1 m steps).
  for (const auto& e : ppd::odo::kittiErrors(truth, synthetic(1.1), {10, 50, 100})) {
    EXPECT_GE(e.translation, 0.1 - 1e-9) << e.length;
    EXPECT_LE(e.translation, 0.1 * (e.length + 1.0) / e.length + 1e-9) << e.length;
  }
}

TEST(Calibration, ReadsKittiAndOpenCvFilesAndRefusesGarbage) {
  const std::string dir = testing::TempDir();
  const std::string kitti = dir + "/calib-k.txt", yaml = dir + "/calib.yaml", bad = dir + "/calib-bad.yaml";
  std::FILE* f = std::fopen(kitti.c_str(), "w");
  std::fputs("P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n", f);
  std::fclose(f);
  auto k = ppd::odo::readCalibration(kitti);
  EXPECT_DOUBLE_EQ(k.fx, 718.856);
  EXPECT_DOUBLE_EQ(k.cy, 185.2157);
  {
    cv::FileStorage fs(yaml, cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 720;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(1000, 0, 640, 0, 1001, 360, 0, 0, 1));
  }
  k = ppd::odo::readCalibration(yaml);
  EXPECT_DOUBLE_EQ(k.fy, 1001);
  EXPECT_EQ(k.width, 1280);
  f = std::fopen(bad.c_str(), "w");
  std::fputs("%YAML:1.0\ncamera_matrix: [1, 2\n", f);
  std::fclose(f);
  EXPECT_THROW(ppd::odo::readCalibration(bad), std::runtime_error);
  EXPECT_THROW(ppd::odo::readCalibration(dir + "/none.yaml"), std::runtime_error);
  std::remove(kitti.c_str());
  std::remove(yaml.c_str());
  std::remove(bad.c_str());
}

// The odometry over a KITTI sequence of the shared data, as KITTI errors over `lengths`.
std::vector<ppd::odo::SegmentError> kittiRun(const std::string& name, const std::vector<double>& lengths,
                                             int& measured) {
  const std::string seq = sharedData() + "/kitti-odometry/" + name;
  std::vector<std::string> images;
  for (const auto& e : std::filesystem::directory_iterator(seq + "/image_0")) images.push_back(e.path().string());
  std::sort(images.begin(), images.end());
  ppd::odo::OdometryParams p;
  p.intrinsics = ppd::odo::readKittiCalibration(seq + "/calib.txt");
  const cv::Mat first = cv::imread(images.at(0), cv::IMREAD_GRAYSCALE);
  p.intrinsics.width = first.cols;
  p.intrinsics.height = first.rows;
  p.mount.height = 1.65;
  ppd::odo::VisualOdometry vo(p);
  std::vector<ppd::odo::KittiPose> est;
  measured = 0;
  for (const std::string& f : images) {
    const auto step = vo.process(cv::imread(f, cv::IMREAD_GRAYSCALE), 0.1);
    measured += step.valid;
    ppd::odo::KittiPose pose = ppd::odo::KittiPose::eye();
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 4; j++) pose(i, j) = vo.pose()(i, j);
    est.push_back(pose);
  }
  auto truth = ppd::odo::readKittiPoses(sharedData() + "/kitti-odometry/poses/" + name + ".txt");
  truth.resize(est.size());
  return ppd::odo::kittiErrors(truth, est, lengths);
}

bool haveKitti() { return std::filesystem::exists(sharedData() + "/kitti-odometry/00/calib.txt"); }

TEST(VisualOdometry, KittiSequence00WithinTheTargets) {
  if (!haveKitti()) GTEST_SKIP() << "no KITTI data under PPD_SHARED_DATA=" << sharedData();
  // Issue 4: at most 5 % and 0.03 deg/m at 50 and 100 m (this code measured
  // 1.37 % / 0.0292 and 1.43 % / 0.0221; libviso2's VISO2-M gives 16.8 % / 0.14
  // and 15.8 % / 0.13 on these frames).
  int measured = 0;
  const auto errors = kittiRun("00", {50, 100}, measured);
  EXPECT_GE(measured, 155);
  ASSERT_EQ(errors.size(), 2u);
  for (const auto& e : errors) {
    EXPECT_LT(e.translation, 0.05) << e.length << " m";
    EXPECT_LT(e.rotation * 180 / M_PI, 0.03) << e.length << " m";
  }
}

TEST(VisualOdometry, KittiSequence06WithinTheTarget) {
  if (!haveKitti()) GTEST_SKIP() << "no KITTI data under PPD_SHARED_DATA=" << sharedData();
  // Issue 4: at most 6 % at 25 m (measured 4.06 %; VISO2-M 28.5 %). The
  // camera looks about 1 degree down at this road: the learnt road pitch matters.
  int measured = 0;
  const auto errors = kittiRun("06", {25}, measured);
  EXPECT_GE(measured, 49);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_LT(errors[0].translation, 0.06);
}

namespace {

std::string scenarioFile(const char* name) { return sourceRoot() + "/scenarios/" + name + ".json"; }

}  // namespace

TEST(EgoMotion, RenderedDriveWithATurnAndAStop) {
  // Issue 4's simulator targets: speed error below 3 % RMS while moving,
  // stopped frames below 0.1 m/s, end point within 2 % of the distance driven.
  using namespace ppd::sim;
  Drive drive({Scenario::load(scenarioFile("turn-left"), 4), Scenario::load(scenarioFile("normal-stop"), 4)});
  Renderer renderer = ppd::test::testRenderer(drive);
  ppd::odo::OdometryParams p;
  p.intrinsics = renderer.intrinsics();
  p.mount = renderer.mount();
  ppd::odo::EgoMotionEstimator ego(p);
  const ppd::test::RenderedRun run = ppd::test::runOnRenderedDrive(drive, renderer, ego);
  const auto c = ppd::odo::compareTrajectories(run.truth, run.estimate);
  EXPECT_GT(c.moving, drive.frameCount() / 2);
  EXPECT_GT(c.stopped, 40);
  EXPECT_LT(c.speed_rms, 0.03);
  EXPECT_EQ(c.stopped_over, 0) << "largest " << c.stopped_max << " m/s";
  EXPECT_LT(c.endpoint_error, 0.02 * c.distance) << "driven " << c.distance << " m";
  std::printf("speed %.2f %% RMS, stopped max %.3f m/s, end point %.2f %%, ATE %.2f m over %.0f m\n",
              100 * c.speed_rms, c.stopped_max, 100 * c.endpoint_error / c.distance, c.ate_rms, c.distance);
}

TEST(MotionFilter, SmoothsNoisyStepsAndFollowsBrakingWithoutLag) {
  // 30 fps: 12 m/s for 2 s, braking at 4 m/s² to a stop, standing 1 s; each
  // step's length carries 8 % noise, as at 640x360.
  ppd::odo::MotionFilter f;
  cv::RNG rng(7);
  const double dt = 1.0 / 30;
  double v = 12, t = 0, worst_speed = 0, sq = 0;
  int n = 0;
  for (int i = 0; i < 30 * 7; i++) {
    t += dt;
    const double a = t > 2 ? -4.0 : 0.0;
    v = std::max(0.0, v + a * dt);
    const bool stopped = v == 0;
    f.push(t, dt, v * dt * (1 + rng.gaussian(0.08)), 0, stopped, !stopped);
    if (t > 0.5 && v > 3) {
      const double e = (f.speed() - v) / v;
      sq += e * e;
      n++;
      worst_speed = std::max(worst_speed, std::abs(f.speed() - v));
      if (t > 3) {
        EXPECT_NEAR(f.accel(), -4.0, 2.0) << "t " << t;
      }
    }
    if (stopped) {
      EXPECT_EQ(f.speed(), 0.0);
      EXPECT_EQ(f.accel(), 0.0);
    }
  }
  EXPECT_LT(std::sqrt(sq / n), 0.05);  // the raw steps: 8 %; measured 4.1 %
  EXPECT_LT(worst_speed, 1.0);
}

TEST(MotionFilter, AKeyframeJumpAtAStandstillIsNotAStart) {
  // Measured on a VP8 drive at 15 fps: standing still, a keyframe made one
  // step of 7 cm between two stationary frames; the filter read 0.32 m/s and
  // 5 m/s², which broke a 19 s long stop into two short ones.
  ppd::odo::MotionFilter f;
  const double dt = 1.0 / 15;
  double t = 0;
  for (int i = 0; i < 30; i++) f.push(t += dt, dt, 0, 0, true, false);
  f.push(t += dt, dt, 0.07, 0, false, true);
  EXPECT_LT(f.speed(), 0.05);
  EXPECT_LT(std::abs(f.accel()), 0.5);
  f.push(t += dt, dt, 0, 0, true, false);
  EXPECT_EQ(f.speed(), 0.0);

  // A real start from there, at 3 m/s², is followed (its first step held
  // one frame, then applied).
  double v = 0, worst = 0;
  for (int i = 0; i < 45; i++) {
    v += 3.0 * dt;
    f.push(t += dt, dt, (v - 1.5 * dt) * dt, 0, false, true);
    worst = std::max(worst, std::abs(f.speed() - v));
  }
  EXPECT_LT(worst, 0.5);
  EXPECT_NEAR(f.accel(), 3.0, 1.0);
}

TEST(MotionFilter, AKeyframesBackAndForthAtAStandstillIsNoStart) {
  // Measured on a 640x360 VP8 drive at 15 fps (256 kbit/s), standing still:
  // the last frame before a keyframe and the keyframe moved the camera 1.9 cm
  // back and 0.7 cm forward, 3 cm sideways between them. Their lengths, 2.0
  // and 3.2 cm, read 0.36 m/s and broke a long stop; the car's advance along
  // its axis (what ppdodometry gives the filter) does not.
  const double dt = 1.0 / 15;
  auto peak = [&](double first, double second) {
    ppd::odo::MotionFilter f;
    double t = 0, worst = 0;
    for (int i = 0; i < 30; i++) f.push(t += dt, dt, 0, 0, true, false);
    f.push(t += dt, dt, first, 0, false, true);
    worst = std::max(worst, f.speed());
    f.push(t += dt, dt, second, 0, false, true);
    worst = std::max(worst, f.speed());
    f.push(t += dt, dt, 0, 0, true, false);
    EXPECT_EQ(f.speed(), 0.0);
    return worst;
  };
  EXPECT_LT(peak(-0.019, 0.0074), 0.1);
  EXPECT_GT(peak(0.020, 0.032), 0.3);  // the lengths: what a long stop could not survive
}

TEST(MotionFilter, ASpeedItDisbelievedIsTakenWhenTheStepsAgreeOnIt) {
  // A stationary frame wrongly flagged at 10 m/s (the filter reads zero):
  // the next steps, all about 10 m/s, bring it back within two frames.
  ppd::odo::MotionFilter f;
  const double dt = 1.0 / 30;
  double t = 0;
  for (int i = 0; i < 30; i++) f.push(t += dt, dt, 10 * dt, 0, false, true);
  EXPECT_NEAR(f.speed(), 10.0, 0.3);
  f.push(t += dt, dt, 0, 0, true, false);
  EXPECT_EQ(f.speed(), 0.0);
  f.push(t += dt, dt, 10 * dt, 0, false, true);
  f.push(t += dt, dt, 10.2 * dt, 0, false, true);
  EXPECT_NEAR(f.speed(), 10.2, 0.3);
  // And three steps that disagree are taken too: the filter never locks.
  for (int i = 0; i < 30; i++) f.push(t += dt, dt, 0.0, 0, true, false);
  f.push(t += dt, dt, 6 * dt, 0, false, true);
  f.push(t += dt, dt, 9 * dt, 0, false, true);
  f.push(t += dt, dt, 12 * dt, 0, false, true);
  EXPECT_GT(f.speed(), 8.0);
}

TEST(MotionFilter, StepsNoMovingCarCouldMakeAreNotTakenUnlessTheyPersist) {
  // At 27 m/s (a freeway), three steps of 1.4 m/s (the road view matching a
  // lane line's ridge) would need 600 m/s²: the speed stays. A filter that
  // was wrong is not locked either: steps that keep saying 15 m/s are taken
  // after a few frames.
  ppd::odo::MotionFilter f;
  const double dt = 1.0 / 25;
  double t = 0;
  for (int i = 0; i < 50; i++) f.push(t += dt, dt, 27 * dt, 0, false, true);
  for (int i = 0; i < 3; i++) {
    f.push(t += dt, dt, 1.4 * dt, 0, false, true);
    EXPECT_NEAR(f.speed(), 27.0, 0.5) << i;
  }
  for (int i = 0; i < 5; i++) f.push(t += dt, dt, 27 * dt, 0, false, true);
  EXPECT_NEAR(f.speed(), 27.0, 0.5);
  for (int i = 0; i < 15; i++) f.push(t += dt, dt, 15 * dt, 0, false, true);
  EXPECT_NEAR(f.speed(), 15.0, 1.0);
  // Hard braking (8 m/s²) is followed all the way.
  ppd::odo::MotionFilter b;
  double v = 27;
  for (int i = 0; i < 25; i++) b.push(t += dt, dt, 27 * dt, 0, false, true);
  for (int i = 0; i < 75 && v > 3; i++) {
    v -= 8 * dt;
    b.push(t += dt, dt, v * dt, 0, false, true);
  }
  EXPECT_NEAR(b.speed(), v, 1.0);
}

TEST(TrajectoryMetrics, ScaledEstimateGivesItsScaleAsSpeedBiasAndEndPointError) {
  const auto truth = ppd::odo::egoSamplesFromPoses(synthetic(1.0), 0.1);
  const auto est = ppd::odo::egoSamplesFromPoses(synthetic(1.03), 0.1);
  const auto c = ppd::odo::compareTrajectories(truth, est);
  EXPECT_EQ(c.frames, 200);
  EXPECT_NEAR(c.distance, 199.0, 0.5);
  EXPECT_NEAR(c.speed_mean, 0.03, 1e-9);
  EXPECT_NEAR(c.speed_rms, 0.03, 1e-9);
  EXPECT_NEAR(c.endpoint_error, 0.03 * c.distance, 0.01 * c.distance);
  EXPECT_EQ(ppd::odo::compareTrajectories(truth, truth).ate_rms, 0.0);
}
