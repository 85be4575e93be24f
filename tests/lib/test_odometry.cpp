// Visual odometry on real frames (KITTI), and the KITTI metric itself.
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/visual_odometry.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>

namespace {

std::string sharedData() {
  const char* d = std::getenv("PPD_SHARED_DATA");
  return d ? d : "";
}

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

TEST(VisualOdometry, KittiSequence00WithinTheMeasuredErrors) {
  const std::string seq = sharedData() + "/kitti-odometry/00";
  if (!std::filesystem::exists(seq + "/calib.txt")) GTEST_SKIP() << "no KITTI data at " << seq;
  std::vector<std::string> images;
  for (const auto& e : std::filesystem::directory_iterator(seq + "/image_0")) images.push_back(e.path().string());
  std::sort(images.begin(), images.end());
  ppd::odo::OdometryParams p;
  p.intrinsics = ppd::odo::readKittiCalibration(seq + "/calib.txt");
  p.intrinsics.width = 1241;
  p.intrinsics.height = 376;
  p.mount.height = 1.65;
  ppd::odo::VisualOdometry vo(p);
  std::vector<ppd::odo::KittiPose> est;
  int measured = 0;
  for (const std::string& f : images) {
    const auto step = vo.process(cv::imread(f, cv::IMREAD_GRAYSCALE), 0.1);
    measured += step.valid;
    ppd::odo::KittiPose pose = ppd::odo::KittiPose::eye();
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 4; j++) pose(i, j) = vo.pose()(i, j);
    est.push_back(pose);
  }
  auto truth = ppd::odo::readKittiPoses(sharedData() + "/kitti-odometry/poses/00.txt");
  truth.resize(est.size());
  EXPECT_GE(measured, 155);
  // Issue 4's targets: at most 5 % and 0.03 deg/m at 50 and 100 m (this code
  // measured 1.61 % / 0.0292 and 1.44 % / 0.0221; libviso2's VISO2-M gives
  // 16.8 % / 0.14 and 15.8 % / 0.13 on these frames).
  for (const auto& e : ppd::odo::kittiErrors(truth, est, {50, 100})) {
    EXPECT_LT(e.translation, 0.05) << e.length << " m";
    EXPECT_LT(e.rotation * 180 / M_PI, 0.03) << e.length << " m";
  }
}
