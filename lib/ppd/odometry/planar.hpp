// The 4-DoF planar motion model of the paper (section 4.1, equations 1-2): a
// car turns (yaw θ) and pitches a little (ε) and moves in direction φ on the
// ground plane, so that R = Ry(θ) Rx(ε), t = (sin φ, 0, cos φ) up to scale.
// Three correspondences fix (θ, ε, φ); the solver runs Newton's method on the
// epipolar constraint x2' E x1 = 0, E = [t]x R, inside RANSAC with the
// Sampson distance and an adaptive iteration count.
//
// Coordinates are normalised image coordinates (K^-1 [u v 1]) in OpenCV's
// camera frame (x right, y down, z forward); a point X1 in the first camera
// is X2 = R X1 + s t in the second.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace ppd::odo {

struct PlanarMotion {
  double yaw = 0;      // θ, radians, rotation about the camera's y axis
  double pitch = 0;    // ε, radians, rotation about its x axis
  double heading = 0;  // φ, radians, direction of t in the x-z plane, t up to sign (|φ| <= 90°)

  cv::Matx33d rotation() const;
  cv::Vec3d direction() const;  // unit translation
  cv::Matx33d essential() const;
};

// Motion from exactly three correspondences, by Newton's method from `start`.
// False when it does not converge (degenerate or inconsistent points).
bool solvePlanarThreePoint(const cv::Point2d x1[3], const cv::Point2d x2[3], PlanarMotion& out,
                           const PlanarMotion& start = PlanarMotion());

// First-order geometric distance of a correspondence to the epipolar
// geometry of E, in normalised units (squared).
double sampsonDistanceSquared(const cv::Matx33d& E, const cv::Point2d& x1, const cv::Point2d& x2);
// The same distance with the sign of x2' E x1 (for least squares).
double signedSampsonDistance(const cv::Matx33d& E, const cv::Point2d& x1, const cv::Point2d& x2);

struct RansacParams {
  double threshold = 1.5 / 700.0;  // Sampson distance for an inlier, normalised units
  double confidence = 0.999;       // of having drawn one all-inlier sample
  int max_iterations = 400;
  int min_iterations = 10;
  uint64_t seed = 1;
};

struct RansacResult {
  bool ok = false;
  PlanarMotion motion;
  std::vector<uint8_t> inliers;  // per correspondence
  int inlier_count = 0;
  int iterations = 0;
};

// Least-squares refinement of a planar motion on the correspondences marked in
// `use` (Gauss-Newton on the Sampson distances); returns the refined motion.
PlanarMotion refinePlanar(const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                          const std::vector<uint8_t>& use, const PlanarMotion& start, int iterations = 8);

// The one of an essential matrix's four poses (two rotations, t or -t) that
// puts the most correspondences in front of both cameras, as OpenCV's
// recoverPose picks it, for a fraction of its cost: each point's depths are
// the two rays' closest approach (2x2 least squares) rather than a 4x4 SVD
// per point and pose. A point counts when both depths are in (0, max_depth)
// (units of the baseline). Returns that count; R, t: X2 = R X1 + t, |t| = 1.
int poseFromEssential(const cv::Matx33d& E, const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                      double max_depth, cv::Matx33d& R, cv::Vec3d& t);

// Robust planar motion from correspondences (x1[i] <-> x2[i]); needs >= 3.
RansacResult ransacPlanar(const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                          const RansacParams& params = RansacParams());

}  // namespace ppd::odo
