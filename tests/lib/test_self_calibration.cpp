// The camera learnt from the video alone, on rendered drives with a known camera.
#include "ppd/odometry/ego_motion.hpp"
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/self_calibration.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"

#include "rendered_odometry.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

using ppd::test::sourceRoot;

namespace {

constexpr double kDeg = CV_PI / 180;

struct CalibrationRun {
  ppd::odo::CameraEstimate estimate;
  ppd::odo::TrajectoryComparison trajectory;
  ppd::Intrinsics truth_k;
  ppd::CameraMount truth_mount;
  ppd::Intrinsics working_k;
  ppd::CameraMount working_mount;
};

// Renders `scenario` (its camera: 72 degrees, 1.25 m, 3 degrees down) and runs the odometry over it with
// no calibration: the default 60 degree, 1.4 m, level camera to start from.
CalibrationRun selfCalibrate(const std::string& scenario, uint64_t seed) {
  using namespace ppd::sim;
  Drive drive({Scenario::load(scenario, seed)});
  Renderer renderer = ppd::test::testRenderer(drive);
  ppd::odo::OdometryParams p;
  p.intrinsics = ppd::Intrinsics::fromHorizontalFov(960, 540, 60.0);
  p.mount = ppd::CameraMount{1.4, 0.0};
  p.self_calibrate_focal = p.self_calibrate_height = true;
  ppd::odo::EgoMotionEstimator ego(p);
  const ppd::test::RenderedRun run = ppd::test::runOnRenderedDrive(drive, renderer, ego);
  CalibrationRun r;
  std::printf("lane width %.2f m: ", drive.road().spec().lane_width);
  r.estimate = ego.odometry().cameraEstimate();
  r.trajectory = ppd::odo::compareTrajectories(run.truth, run.estimate);
  r.truth_k = renderer.intrinsics();
  r.truth_mount = renderer.mount();
  r.working_k = ego.odometry().intrinsics();
  r.working_mount = ego.odometry().mount();
  const auto& e = r.estimate;
  std::printf("focal %.1f px (true %.1f, %+.1f %%, sigma %.1f %%, %s, %.0f deg turned), height %.3f m (true %.3f, "
              "%+.1f %%, sigma %.3f, %s, %d lane views), pitch %.2f deg (true %.2f, sigma %.2f); working focal %.1f "
              "height %.3f; speed %.2f %% RMS (learning included)\n",
              e.intrinsics.fx, r.truth_k.fx, 100 * (e.intrinsics.fx / r.truth_k.fx - 1), 100 * e.focal_sigma,
              e.focal_measured ? "measured" : "prior", e.turned / kDeg, e.mount.height, r.truth_mount.height,
              100 * (e.mount.height / r.truth_mount.height - 1), e.height_sigma,
              e.height_measured ? "measured" : "prior", e.lane_views, e.mount.pitch / kDeg,
              r.truth_mount.pitch / kDeg, e.pitch_sigma / kDeg, r.working_k.fx, r.working_mount.height,
              100 * r.trajectory.speed_rms);
  return r;
}

std::string testScenario(const char* name) { return sourceRoot() + "/tests/data/" + name + ".json"; }

}  // namespace

TEST(SelfCalibration, ARenderedDriveWithBendsGivesTheCamera) {
  // Issue 24's targets: focal length within 5 %, height within 5 %, pitch
  // within 0.5 degrees, from a camera unlike the default in all three.
  const CalibrationRun r = selfCalibrate(testScenario("self-calibration-drive"), 11);
  const auto& e = r.estimate;
  EXPECT_TRUE(e.focal_measured);
  EXPECT_NEAR(e.intrinsics.fx / r.truth_k.fx, 1.0, 0.05);
  EXPECT_TRUE(e.height_measured);
  EXPECT_NEAR(e.mount.height / r.truth_mount.height, 1.0, 0.05);
  EXPECT_TRUE(e.pitch_measured);
  EXPECT_NEAR(e.mount.pitch / kDeg, r.truth_mount.pitch / kDeg, 0.5);
  // The uncertainties it gives cover its errors.
  EXPECT_LT(std::abs(std::log(e.intrinsics.fx / r.truth_k.fx)), 2.5 * e.focal_sigma);
  EXPECT_LT(std::abs(e.mount.height - r.truth_mount.height), 2.5 * e.height_sigma);
}

TEST(SelfCalibration, AStraightRoadLeavesTheFocalLengthToItsPrior) {
  // Driving straight, every focal length explains the road's motion alike:
  // the estimate must say so (the prior, with the prior's uncertainty) and
  // the odometry keep its focal length, while the lane lines still give the
  // height and the horizon.
  const CalibrationRun r = selfCalibrate(testScenario("self-calibration-straight"), 5);
  const auto& e = r.estimate;
  EXPECT_FALSE(e.focal_measured);
  EXPECT_GT(e.focal_sigma, 0.2);
  EXPECT_NEAR(r.working_k.fx, ppd::Intrinsics::fromHorizontalFov(960, 540, 60.0).fx, 1e-6);
  EXPECT_TRUE(e.height_measured);
  EXPECT_NEAR(e.mount.height / r.truth_mount.height, 1.0, 0.05);
  EXPECT_TRUE(e.horizon_from_lanes);
  EXPECT_NEAR(e.horizon_row, r.truth_k.cy - r.truth_k.fy * std::tan(r.truth_mount.pitch), 3.0);
}

TEST(SelfCalibration, LearningThePitchWhileDrivingIsNoAcceleration) {
  // A clip that starts at speed with the camera 3 degrees down and a level
  // prior: the first steps are scaled with a pitch still on its way, and
  // their lengths drift with it. That drift is no acceleration of the car
  // (on a freeway clip it was a 5 m/s^2 "sudden acceleration" in the first
  // two seconds); the speed must still be the car's once it has settled.
  using namespace ppd::sim;
  Drive drive({Scenario::load(testScenario("self-calibration-straight"), 5)});
  Renderer renderer = ppd::test::testRenderer(drive);
  ppd::odo::OdometryParams p;
  p.intrinsics = ppd::Intrinsics::fromHorizontalFov(960, 540, 72.0);
  p.mount = ppd::CameraMount{1.25, 0.0};
  // A prior worth ten steps: the pitch takes seconds to settle, as the
  // first directions of travel of a real clip made it (they are unbiased here).
  p.mount_pitch_weight = 10;
  ppd::odo::EgoMotionEstimator ego(p);
  cv::Mat bgr, gray;
  double worst_accel = 0, worst_true_accel = 0, speed_error = 0;
  const long long frames = std::llround(6 * drive.fps());
  for (long long n = 0; n < frames; n++) {
    const FrameState& f = drive.frame(n);
    renderer.render(f, drive.road(), bgr);
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    const ppd::odo::EgoMotion m = ego.process(gray, 1.0 / drive.fps());
    worst_accel = std::max(worst_accel, std::abs(m.accel_long));
    if (n > 0) worst_true_accel = std::max(worst_true_accel, std::abs(f.ego.speed - drive.frame(n - 1).ego.speed) * drive.fps());
    if (n == frames - 1) speed_error = m.speed / f.ego.speed - 1;
  }
  std::printf("pitch learnt %.2f deg (true 3.00); |accel| at most %.2f m/s^2 (true %.2f); speed %+.1f %% at 6 s\n",
              ego.odometry().roadPitch() / kDeg, worst_accel, worst_true_accel, 100 * speed_error);
  EXPECT_NEAR(ego.odometry().roadPitch() / kDeg, 3.0, 0.5);
  // The filter's own noise at 15 fps is about 1.5 m/s^2; followed from the
  // first step, the settling pitch reads 2.4.
  EXPECT_LT(worst_accel, worst_true_accel + 2.0);
  EXPECT_LT(std::abs(speed_error), 0.05);
}

TEST(SelfCalibration, TheEstimateWrittenIsTheCalibrationReadBack) {
  ppd::odo::CameraEstimate e;
  e.intrinsics = ppd::Intrinsics::fromHorizontalFov(1280, 720, 58.0);
  e.mount = ppd::CameraMount{1.17, -3.0 * kDeg};
  e.focal_sigma = 0.35;
  e.height_sigma = 0.04;
  e.height_measured = true;
  e.pitch_sigma = 0.1 * kDeg;
  const std::string path = testing::TempDir() + "/self-calibration.yaml";
  ppd::odo::writeCameraCalibration(path, e);
  const ppd::odo::CameraCalibration c = ppd::odo::readCameraCalibration(path);
  EXPECT_NEAR(c.intrinsics.fx, e.intrinsics.fx, 1e-9);
  EXPECT_NEAR(c.intrinsics.cy, 360.0, 1e-9);
  EXPECT_EQ(c.intrinsics.width, 1280);
  EXPECT_EQ(c.intrinsics.height, 720);
  EXPECT_NEAR(c.camera_height, 1.17, 1e-9);
  EXPECT_NEAR(c.camera_pitch, -3.0 * kDeg, 1e-9);
  // A file without the mount leaves it to the element's properties.
  const std::string kitti_path = testing::TempDir() + "/calib.txt";
  std::FILE* f = std::fopen(kitti_path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n", f);
  std::fclose(f);
  const ppd::odo::CameraCalibration kitti = ppd::odo::readCameraCalibration(kitti_path);
  EXPECT_EQ(kitti.camera_height, 0.0);
  EXPECT_TRUE(std::isnan(kitti.camera_pitch));
}
