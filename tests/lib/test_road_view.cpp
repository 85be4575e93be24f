// What ppdodometry needs from real dashcam video: the fixed foreground (a
// bonnet) found and left out, and the step's length from the road's dense
// shift where the road has no corners.
#include "ppd/odometry/road_shift.hpp"
#include "ppd/odometry/static_mask.hpp"
#include "ppd/odometry/visual_odometry.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>
#include <random>

using ppd::test::sharedData;

namespace {

// A road of random blotches (lane-dash sized and smaller) seen by a camera
// `height` above it, pitched `pitch` down, after driving `z` metres.
cv::Mat roadImage(const ppd::Intrinsics& k, double height, double pitch, double z, const cv::Mat& texture,
                  double texture_step) {
  cv::Mat mx(k.height, k.width, CV_32F), my(k.height, k.width, CV_32F);
  const double sp = std::sin(pitch), cp = std::cos(pitch);
  for (int v = 0; v < k.height; v++)
    for (int u = 0; u < k.width; u++) {
      // The pixel's ray in the road-aligned frame (y down), cut with the road.
      const double xc = (u - k.cx) / k.fx, yc = (v - k.cy) / k.fy;
      const double yr = yc * cp + sp, zr = -yc * sp + cp;
      if (yr <= 1e-3) {
        mx.at<float>(v, u) = my.at<float>(v, u) = -1;
        continue;
      }
      const double s = height / yr, X = xc * s, Z = zr * s + z;
      mx.at<float>(v, u) = float(X / texture_step + texture.cols / 2);
      my.at<float>(v, u) = float(Z / texture_step);
    }
  cv::Mat out;
  cv::remap(texture, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(90));
  return out;
}

cv::Mat blotchTexture(int cols, int rows, unsigned seed) {
  std::mt19937 random(seed);
  cv::Mat t(rows, cols, CV_8UC1, cv::Scalar(90));
  for (int i = 0; i < rows * cols / 400; i++) {
    const int x = int(random() % unsigned(cols)), y = int(random() % unsigned(rows));
    const int w = 2 + int(random() % 12u), h = 2 + int(random() % 40u);
    cv::rectangle(t, cv::Rect(x, y, w, h), cv::Scalar(double(40 + random() % 180u)), cv::FILLED);
  }
  cv::GaussianBlur(t, t, cv::Size(5, 5), 1.2);
  return t;
}

}  // namespace

TEST(RoadShift, MeasuresTheStepOnASmoothRoadWithin2Percent) {
  // A road of sparse blotches, 5 cm texels, 1280x720 with a 58 degree view:
  // steps of 0.6 to 1.4 m (54 to 126 km/h at 25 fps), also with the camera
  // pitched 3 degrees up as Udacity's is.
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(1280, 720, 58);
  const cv::Mat texture = blotchTexture(400, 2400, 3);
  ppd::odo::RoadShiftEstimator road;
  for (double pitch : {0.0, -3 * M_PI / 180}) {
    for (double step : {0.6, 1.0, 1.4}) {
      const cv::Mat a = roadImage(k, 1.4, pitch, 10.0, texture, 0.05);
      const cv::Mat b = roadImage(k, 1.4, pitch, 10.0 + step, texture, 0.05);
      const ppd::odo::RoadShift s = road.measure(a, b, k, 1.4, pitch, cv::Matx33d::eye(), 719, 3.0);
      ASSERT_TRUE(s.valid) << "pitch " << pitch << " step " << step << " response " << s.response;
      EXPECT_NEAR(s.forward, step, 0.02 * step) << "pitch " << pitch;
      EXPECT_NEAR(s.lateral, 0.0, 0.05);
    }
  }
}

TEST(RoadShift, NoRoadInViewIsNoMeasurement) {
  // A camera looking up at the sky sees no road below the horizon.
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(640, 360, 60);
  const cv::Mat sky(360, 640, CV_8UC1, cv::Scalar(200));
  ppd::odo::RoadShiftEstimator road;
  const ppd::odo::RoadShift s = road.measure(sky, sky, k, 1.4, -0.6, cv::Matx33d::eye(), 359, 2.0);
  EXPECT_FALSE(s.valid);
  EXPECT_FALSE(s.attempted);
}

TEST(FixedBottomEdge, FindsABonnetAboveItsEdgeAndNothingWithoutOne) {
  // A moving road (the texture shifted each frame) with a bonnet, a dark
  // band with a few moving reflections, over rows 300-359 of 640x360.
  const cv::Mat texture = blotchTexture(640, 4000, 5);
  ppd::odo::FixedBottomEdge with_bonnet, without;
  std::mt19937 random(11);
  for (int f = 0; f < 40; f++) {
    cv::Mat frame = texture.rowRange(f * 17, f * 17 + 360).clone();
    without.update(frame);
    frame.rowRange(300, 360).setTo(cv::Scalar(30));
    for (int r = 0; r < 3; r++)  // reflections that move with the scene
      cv::circle(frame, cv::Point(int(random() % 640u), 320 + int(random() % 30u)), 6, cv::Scalar(120), cv::FILLED);
    with_bonnet.update(frame);
  }
  ASSERT_TRUE(with_bonnet.known());
  EXPECT_GT(with_bonnet.lowestRoadRow(), 280);
  EXPECT_LT(with_bonnet.lowestRoadRow(), 300);
  EXPECT_EQ(without.lowestRoadRow(), 359);
}

TEST(StaticRegionMask, MarksCellsWhoseMatchesStayWhileTheSceneMoves) {
  // 200 matches moving 5 px and 40 in one corner that never move (a
  // burned-in logo): after a few frames only the corner is static.
  ppd::odo::StaticRegionMask mask;
  std::vector<cv::Point2f> a, b;
  for (int i = 0; i < 200; i++) {
    const cv::Point2f p(float(50 + (i * 37) % 500), float(40 + (i * 53) % 280));
    a.push_back(p);
    b.push_back(p + cv::Point2f(5, 2));
  }
  for (int i = 0; i < 40; i++) {
    const cv::Point2f p(float(580 + i % 5 * 10), float(320 + i / 5 * 4));
    a.push_back(p);
    b.push_back(p);
  }
  for (int f = 0; f < 10; f++) EXPECT_TRUE(mask.update(cv::Size(640, 360), a, b));
  EXPECT_TRUE(mask.isStatic(cv::Point2f(590, 330)));
  EXPECT_FALSE(mask.isStatic(cv::Point2f(200, 150)));
  EXPECT_LT(mask.coverage(), 0.02);
  // A car standing still sees everything still: nothing is learnt.
  ppd::odo::StaticRegionMask still;
  EXPECT_FALSE(still.update(cv::Size(640, 360), a, a));
  EXPECT_EQ(still.staticCellCount(), 0);
}

TEST(RealFootage, TheUdacityBonnetIsFoundAndSolidWhiteRightHasNone) {
  const std::string dir = sharedData() + "/dashcam/";
  if (!std::filesystem::exists(dir + "udacity-project-small2.mp4"))
    GTEST_SKIP() << "no dashcam clips under PPD_SHARED_DATA=" << sharedData();
  // Looked at on the frames: Udacity's bonnet begins at rows 660-700 of
  // 720 (higher in the middle); solidWhiteRight.mp4 shows no bonnet.
  for (const auto& [clip, lo, hi] : {std::tuple<const char*, double, double>{"udacity-project-small2.mp4", 630, 705},
                                     {"solidWhiteRight.mp4", 539, 539}}) {
    cv::VideoCapture cap(dir + clip);
    ASSERT_TRUE(cap.isOpened()) << clip;
    ppd::odo::FixedBottomEdge edge;
    cv::Mat frame, gray;
    for (int n = 0; n < 60 && cap.read(frame); n++) {
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      edge.update(gray);
    }
    ASSERT_TRUE(edge.known()) << clip;
    EXPECT_GE(edge.lowestRoadRow(), lo) << clip;
    EXPECT_LE(edge.lowestRoadRow(), hi) << clip;
  }
}
