// The planar 3-point solver and its RANSAC (paper 4.1, equations 1-2).
#include "ppd/odometry/planar.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <random>

using ppd::odo::PlanarMotion;

namespace {

constexpr double kDeg = M_PI / 180;

// Points seen by a dashcam (ground, walls, far scenery), before and after `m`.
void scene(const PlanarMotion& m, double scale, int n, std::mt19937& rng, std::vector<cv::Point2d>& x1,
           std::vector<cv::Point2d>& x2) {
  std::uniform_real_distribution<double> X(-15, 15), Y(-6, 1.5), Z(4, 60);
  const cv::Matx33d R = m.rotation();
  const cv::Vec3d t = m.direction() * scale;
  while (int(x1.size()) < n) {
    const cv::Vec3d p(X(rng), Y(rng), Z(rng));
    const cv::Vec3d q = R * p + t;
    if (q[2] < 1) continue;
    x1.emplace_back(p[0] / p[2], p[1] / p[2]);
    x2.emplace_back(q[0] / q[2], q[1] / q[2]);
  }
}

}  // namespace

TEST(PlanarThreePoint, RecoversAKnownMotionExactlyFromNoiseFreePoints) {
  std::mt19937 rng(3);
  for (const PlanarMotion truth : {PlanarMotion{2.0 * kDeg, 0.4 * kDeg, 3.0 * kDeg},
                                   PlanarMotion{-4.0 * kDeg, -0.8 * kDeg, -6.0 * kDeg},
                                   PlanarMotion{0.0, 0.0, 0.0}, PlanarMotion{10 * kDeg, 1 * kDeg, 5 * kDeg}}) {
    // Three equations in three unknowns can have more than one root: every
    // answer must satisfy all three constraints, and from a start at rest
    // (a car's usual motion between frames) most are the true one; the rest
    // are hypotheses RANSAC throws away (measured over 1000 random triples:
    // the true root 100 % at rest, 93 % at 1 degree of yaw, 87 % at 2, 79 % at
    // 4, 67 % at 10).
    int exact = 0, solved = 0;
    for (int trial = 0; trial < 100; trial++) {
      std::vector<cv::Point2d> a, b;
      scene(truth, 1.2, 3, rng, a, b);
      PlanarMotion got;
      if (!ppd::odo::solvePlanarThreePoint(a.data(), b.data(), got)) continue;
      solved++;
      const cv::Matx33d E = got.essential();
      for (int i = 0; i < 3; i++)
        EXPECT_LT(std::abs(cv::Vec3d(b[i].x, b[i].y, 1).dot(E * cv::Vec3d(a[i].x, a[i].y, 1))), 1e-9);
      exact += std::abs(got.yaw - truth.yaw) < 1e-9 && std::abs(got.pitch - truth.pitch) < 1e-9 &&
               std::abs(got.heading - truth.heading) < 1e-9;
    }
    EXPECT_GE(solved, 95);
    EXPECT_GE(exact, 55) << "yaw " << truth.yaw;
    // With more points, RANSAC picks the true root: exact to rounding.
    std::vector<cv::Point2d> a, b;
    scene(truth, 1.2, 200, rng, a, b);
    const auto r = ppd::odo::ransacPlanar(a, b);
    ASSERT_TRUE(r.ok);
    EXPECT_NEAR(r.motion.yaw, truth.yaw, 1e-9);
    EXPECT_NEAR(r.motion.pitch, truth.pitch, 1e-9);
    EXPECT_NEAR(r.motion.heading, truth.heading, 1e-9);
    EXPECT_EQ(r.inlier_count, 200);
  }
}

TEST(PlanarThreePoint, SampsonDistanceIsZeroOnTheModelAndGrowsOffIt) {
  std::mt19937 rng(4);
  const PlanarMotion m{1 * kDeg, 0.2 * kDeg, 2 * kDeg};
  std::vector<cv::Point2d> a, b;
  scene(m, 1.0, 50, rng, a, b);
  const cv::Matx33d E = m.essential();
  for (std::size_t i = 0; i < a.size(); i++) {
    EXPECT_LT(ppd::odo::sampsonDistanceSquared(E, a[i], b[i]), 1e-20);
    // Moving the second point 2 px (at f = 700) off gives a distance of the order of 2 px.
    const cv::Point2d off = b[i] + cv::Point2d(0, 2.0 / 700);
    const double d = std::sqrt(ppd::odo::sampsonDistanceSquared(E, a[i], off)) * 700;
    EXPECT_LT(d, 2.0 + 1e-6);
  }
}

TEST(PlanarRansac, DegradesGracefullyWithNoise) {
  std::mt19937 rng(5);
  const PlanarMotion truth{1.5 * kDeg, 0.3 * kDeg, 2.5 * kDeg};
  for (double noise_px : {0.25, 0.5, 1.0}) {
    std::vector<cv::Point2d> a, b;
    scene(truth, 1.0, 400, rng, a, b);
    std::normal_distribution<double> n(0, noise_px / 700);
    for (auto& p : b) p += cv::Point2d(n(rng), n(rng));
    ppd::odo::RansacParams params;
    params.threshold = 3 * noise_px / 700;
    const auto r = ppd::odo::ransacPlanar(a, b, params);
    ASSERT_TRUE(r.ok);
    SCOPED_TRACE("noise " + std::to_string(noise_px) + " px");
    // Errors grow with the noise and stay small.
    EXPECT_NEAR(r.motion.yaw, truth.yaw, 0.1 * kDeg * noise_px / 0.25);
    EXPECT_NEAR(r.motion.pitch, truth.pitch, 0.1 * kDeg * noise_px / 0.25);
    EXPECT_NEAR(r.motion.heading, truth.heading, 1.0 * kDeg * noise_px / 0.25);
    EXPECT_GT(r.inlier_count, 300);
  }
}

TEST(PlanarRansac, RejectsHalfPlantedOutliers) {
  std::mt19937 rng(6);
  const PlanarMotion truth{-2.0 * kDeg, 0.5 * kDeg, -4.0 * kDeg};
  std::vector<cv::Point2d> a, b;
  scene(truth, 1.0, 300, rng, a, b);
  std::normal_distribution<double> n(0, 0.5 / 700);
  for (auto& p : b) p += cv::Point2d(n(rng), n(rng));
  // As many wrong matches: random points in the image.
  std::uniform_real_distribution<double> u(-0.9, 0.9), v(-0.5, 0.5);
  std::vector<bool> planted(a.size(), false);
  for (int i = 0; i < 300; i++) {
    a.emplace_back(u(rng), v(rng));
    b.emplace_back(u(rng), v(rng));
    planted.push_back(true);
  }
  ppd::odo::RansacParams params;
  params.threshold = 1.5 / 700;
  const auto r = ppd::odo::ransacPlanar(a, b, params);
  ASSERT_TRUE(r.ok);
  int true_in = 0, false_in = 0;
  for (std::size_t i = 0; i < a.size(); i++) {
    if (!r.inliers[i]) continue;
    (planted[i] ? false_in : true_in)++;
  }
  EXPECT_GT(true_in, 270);   // most of the real matches kept
  EXPECT_LT(false_in, 15);   // almost none of the planted ones
  EXPECT_NEAR(r.motion.yaw, truth.yaw, 0.1 * kDeg);
  EXPECT_NEAR(r.motion.heading, truth.heading, 1.5 * kDeg);
  // Adaptive: far fewer draws than the cap at 50 % inliers (about 55 for 0.999).
  EXPECT_LT(r.iterations, 120);
}

TEST(PoseFromEssential, PicksRecoverPosesPoseAndTheTrueMotion) {
  // Driving forwards (t points backwards in the second camera), turning a
  // little, with pixel noise and scenery far beyond the baseline: the pose
  // must be the one OpenCV's recoverPose picks from the same matrix, and the
  // true one.
  std::mt19937 rng(7);
  const cv::Matx33d K(700, 0, 640, 0, 700, 360, 0, 0, 1);
  for (const PlanarMotion truth : {PlanarMotion{1.0 * kDeg, 0.2 * kDeg, 1.0 * kDeg},
                                   PlanarMotion{-3.0 * kDeg, -0.5 * kDeg, -2.0 * kDeg},
                                   PlanarMotion{0.0, 0.0, 0.0}}) {
    std::vector<cv::Point2d> a, b;
    scene(truth, -0.5, 500, rng, a, b);
    std::normal_distribution<double> n(0, 0.5 / 700);
    for (auto& p : b) p += cv::Point2d(n(rng), n(rng));
    std::vector<cv::Point2d> pa, pb;
    for (std::size_t i = 0; i < a.size(); i++) {
      pa.emplace_back(700 * a[i].x + 640, 700 * a[i].y + 360);
      pb.emplace_back(700 * b[i].x + 640, 700 * b[i].y + 360);
    }
    const cv::Mat Em = cv::findEssentialMat(pa, pb, cv::Mat(K), cv::RANSAC, 0.9999, 1.0);
    ASSERT_EQ(Em.rows, 3);
    const cv::Matx33d E(Em(cv::Rect(0, 0, 3, 3)));
    cv::Mat Rm, tm, mask, points;
    const int cv_count = cv::recoverPose(cv::Mat(E), pa, pb, cv::Mat(K), Rm, tm, 1e6, mask, points);
    cv::Matx33d R;
    cv::Vec3d t;
    const int count = ppd::odo::poseFromEssential(E, a, b, 1e6, R, t);
    SCOPED_TRACE("yaw " + std::to_string(truth.yaw / kDeg));
    EXPECT_LT(cv::norm(R - cv::Matx33d(Rm)), 1e-12);
    EXPECT_LT(cv::norm(t - cv::Vec3d(tm)), 1e-12);
    EXPECT_NEAR(count, cv_count, 0.02 * double(a.size()));
    EXPECT_GT(count, 400);
    EXPECT_LT(cv::norm(R - truth.rotation()), 0.2 * kDeg);
    EXPECT_GT(t.dot(-truth.direction()), 0.99);
  }
}
