#include "ppd/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

using ppd::CameraMount;
using ppd::GroundPlane;
using ppd::Intrinsics;

namespace {

// Where a ground point is seen, projected by hand from the camera geometry.
cv::Point2d project(const Intrinsics& k, const CameraMount& m, double X, double Z) {
  // Camera pitched down by p: the optical axis is (0, sin p, cos p) in the
  // level frame (y down); the point is (X, h, Z) in that frame.
  const double s = std::sin(m.pitch), c = std::cos(m.pitch);
  const double y = m.height * c - Z * s, z = m.height * s + Z * c;
  return {k.fx * X / z + k.cx, k.fy * y / z + k.cy};
}

}  // namespace

TEST(Intrinsics, FromFieldOfView) {
  const Intrinsics k = Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  EXPECT_NEAR(k.fx, 640.0 / std::tan(CV_PI / 6), 1e-9);
  EXPECT_DOUBLE_EQ(k.fx, k.fy);
  EXPECT_DOUBLE_EQ(k.cx, 640.0);
  EXPECT_DOUBLE_EQ(k.cy, 360.0);
  const Intrinsics half = k.scaledTo(640, 360);
  EXPECT_DOUBLE_EQ(half.fx, k.fx / 2);
  EXPECT_DOUBLE_EQ(half.cy, 180.0);
}

TEST(GroundPlane, MapsKnownGroundPointsWithinOneCentimetreAtTenMetres) {
  const Intrinsics k = Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  for (double pitch : {0.0, 0.05, -0.02}) {
    const CameraMount m{1.4, pitch};
    const GroundPlane g(k, m);
    for (double X : {-3.5, 0.0, 1.75, 3.5}) {
      for (double Z : {5.0, 10.0, 30.0}) {
        const cv::Point2d px = project(k, m, X, Z);
        auto q = g.imageToGround(px);
        ASSERT_TRUE(q.has_value());
        EXPECT_NEAR(q->x, X, 1e-6);
        EXPECT_NEAR(q->y, Z, 1e-6);
        auto back = g.groundToImage({X, Z});
        ASSERT_TRUE(back.has_value());
        EXPECT_NEAR(back->x, px.x, 1e-6);
        EXPECT_NEAR(back->y, px.y, 1e-6);
      }
    }
    // A pixel error of 0.5 px at 10 m moves the point by less than the depth
    // resolution of the image; check the 1 cm target on exact input.
    const cv::Point2d ten = project(k, m, 0.0, 10.0);
    EXPECT_NEAR(g.imageToGround(ten)->y, 10.0, 0.01);
  }
}

TEST(GroundPlane, NothingAtOrAboveTheHorizon) {
  const Intrinsics k = Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  const GroundPlane g(k, {1.4, 0.0});
  EXPECT_NEAR(g.horizonRow(640), 360.0, 1e-9);
  EXPECT_FALSE(g.imageToGround({640, 360}).has_value());
  EXPECT_FALSE(g.imageToGround({640, 100}).has_value());
  EXPECT_TRUE(g.imageToGround({640, 361}).has_value());
  EXPECT_FALSE(g.groundToImage({0, -5}).has_value());
}

TEST(GroundPlane, FromHomographyOfEitherSign) {
  const Intrinsics k = Intrinsics::fromHorizontalFov(1241, 376, 81.6);
  const GroundPlane ref(k, {1.65, 0.01});
  for (double sign : {1.0, -1.0}) {
    const GroundPlane g(ref.imageToGroundMatrix() * (3.0 * sign));
    auto q = g.imageToGround(*ref.groundToImage({1.0, 12.0}));
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->x, 1.0, 1e-9);
    EXPECT_NEAR(q->y, 12.0, 1e-9);
  }
}

TEST(GroundPlane, EstimatedFromMeasuredPointsLikeTheCalibratedOne) {
  // Eight road points a user might tape-measure, seen by a known camera; the
  // pixels rounded to 0.5 px as a person clicking them would.
  const Intrinsics k = Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  const GroundPlane truth(k, {1.3, 0.03});
  std::vector<cv::Point2d> pixels, ground;
  for (double X : {-2.0, 2.0})
    for (double Z : {5.0, 8.0, 12.0, 20.0}) {
      const cv::Point2d px = *truth.groundToImage({X, Z});
      pixels.emplace_back(std::round(px.x * 2) / 2, std::round(px.y * 2) / 2);
      ground.emplace_back(X, Z);
    }
  double rms = -1;
  const GroundPlane g = GroundPlane::fromCorrespondences(pixels, ground, &rms);
  EXPECT_LT(rms, 0.05);
  // Within 1 cm at 10 m straight ahead, and a few cm beside the lane.
  for (auto [X, Z, tol] : {std::tuple{0.0, 10.0, 0.01}, {1.5, 10.0, 0.02}, {-3.0, 15.0, 0.05}}) {
    const auto q = g.imageToGround(*truth.groundToImage({X, Z}));
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->x, X, tol) << X << ", " << Z;
    EXPECT_NEAR(q->y, Z, tol) << X << ", " << Z;
  }
  // Half-size frames see the same road.
  const GroundPlane half = g.scaled({1280, 720}, {640, 360});
  const cv::Point2d px = *truth.groundToImage({0.5, 9.0});
  const auto q = half.imageToGround(px * 0.5);
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->y, 9.0, 0.02);
  // Too few, or all on one line: refused with a reason.
  EXPECT_THROW(GroundPlane::fromCorrespondences({pixels.begin(), pixels.begin() + 3},
                                                {ground.begin(), ground.begin() + 3}),
               std::invalid_argument);
  std::vector<cv::Point2d> line_px, line_g;
  for (double Z : {5.0, 8.0, 12.0, 20.0, 30.0}) {
    line_px.push_back(*truth.groundToImage({0.0, Z}));
    line_g.emplace_back(0.0, Z);
  }
  EXPECT_THROW(GroundPlane::fromCorrespondences(line_px, line_g), std::invalid_argument);
}
