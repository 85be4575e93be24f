// Where a tracked road user is on the road, and how it moves: a constant-
// velocity Kalman filter of [x, z, vx, vz] in the drive (world) frame, the
// ego frame of the drive's first frame (X right, Z forward, metres).
//
// Measurement: the road point under the bottom centre of the object's box
// (the homography's image of that pixel, ego frame), moved into the world
// frame with the ego pose of that frame. That measurement is linear in the
// state (H = [I 0]), so the filter is a plain Kalman filter, not an EKF: the
// one nonlinearity, pixel -> road, is applied outside the filter and only
// its noise is propagated, to first order, through the Jacobian of the
// homography at the measured pixel. That Jacobian is what makes the noise
// grow with range: along the line of sight the error of a monocular ground
// point is Z² σ_v / (f h) (range squared), across it Z σ_u / f. An EKF on
// the pixel itself would linearise the same map at the prediction instead of
// at the measurement; at the ranges that matter (< 60 m, the bottom edge
// tens of pixels below the horizon) the two agree, and the linear form keeps
// gating and fusion in metres. Time in seconds.
#pragma once

#include "ppd/camera.hpp"

#include <opencv2/core.hpp>

namespace ppd::track {

// The ego car's pose in the drive frame at one frame (as PpdEgoMotionMeta
// gives it): position, heading (positive turns right), forward speed, yaw rate.
struct EgoPose {
  double x = 0, z = 0, yaw = 0;
  double speed = 0, yaw_rate = 0;

  // Ego frame (X right, Z forward) -> drive frame and back.
  cv::Vec2d toWorld(const cv::Vec2d& ego) const;
  cv::Vec2d toEgo(const cv::Vec2d& world) const;
  // The ego car's velocity over the ground, drive frame.
  cv::Vec2d velocity() const;
};

struct GroundFilterParams {
  double accel_noise = 0.6;       // white-acceleration spectral density, m / s^1.5
  // Std of the unknown velocity of a new track, m/s: anything a road user
  // does (a tighter prior pulled new tracks towards standing still, and a
  // car 37 m ahead took 0.5 s to shake it off).
  double initial_speed = 30.0;
  // Std of the box's bottom-centre pixel: a floor plus a share of the box height.
  double pixel_noise = 1.0;       // px
  double pixel_noise_height = 0.04;
  // Beyond this range the measurement is not used (near the horizon a pixel is metres).
  double max_range = 120.0;       // m
  double accel_time = 0.5;        // s: smoothing of the reported acceleration
  double min_heading_speed = 0.5;  // m/s: below it the heading is kept, not recomputed
};

// The state as reported.
struct GroundState {
  cv::Vec2d world, world_velocity, world_acceleration;  // drive frame
  cv::Vec2d ego, ego_velocity;  // relative to the ego car, in its axes; velocity = d/dt of `ego`
  double heading = 0;           // rad, of the velocity over the ground in the drive frame (0: along z)
  double ego_heading = 0;       // the same relative to the ego car's heading
  double range = 0;             // m from the ego car
};

class GroundKalmanFilter {
 public:
  GroundKalmanFilter() = default;
  explicit GroundKalmanFilter(const GroundFilterParams& p) : p_(p) {}

  bool initialised() const { return initialised_; }
  void reset() { initialised_ = false; }
  void predict(double dt);
  // A measured road point (ego frame) of the frame whose ego pose is `ego`,
  // with its covariance (ego frame, from measurementCovariance()). The first
  // one starts the filter. Returns false (and ignores it) when it is not
  // finite or beyond max_range.
  bool correct(const cv::Vec2d& ground_ego, const cv::Matx22d& covariance_ego, const EgoPose& ego);
  // The same, the covariance from the pixel it was seen at on `road`; the
  // box height sets the pixel noise.
  bool correct(const cv::Vec2d& ground_ego, const cv::Point2d& pixel, double box_height, const GroundPlane& road,
               const EgoPose& ego);

  // Squared Mahalanobis distance of a measured road point from the prediction.
  double mahalanobis2(const cv::Vec2d& ground_ego, const cv::Matx22d& covariance_ego, const EgoPose& ego) const;

  // State relative to `ego` (the current frame's pose).
  GroundState state(const EgoPose& ego) const;
  // What a car out of sight is assumed to have done: keep to its lane. The
  // position had its velocity across `direction` (drive frame, any length)
  // been zero for the last `since` seconds of prediction, and the same
  // applied to the state (the covariance is left as it is).
  cv::Vec2d positionAlong(const cv::Vec2d& direction, double since) const;
  void keepAlong(const cv::Vec2d& direction, double since);
  cv::Vec2d position() const { return {x_(0), x_(1)}; }
  cv::Vec2d velocity() const { return {x_(2), x_(3)}; }
  const cv::Matx44d& covariance() const { return P_; }
  const GroundFilterParams& params() const { return p_; }

  // Covariance (ego frame) of the road point seen at `pixel` of `road` with
  // isotropic pixel noise `sigma_px`, to first order. Infinite when the
  // pixel is at or above the horizon.
  static cv::Matx22d measurementCovariance(const GroundPlane& road, const cv::Point2d& pixel, double sigma_px);
  // The same for a road point without its road: a level camera of focal
  // length `focal` px `height` m above the road (the error along the line
  // of sight r² σ / (f h), across it r σ / f).
  static cv::Matx22d nominalCovariance(const cv::Vec2d& ground_ego, double sigma_px, double focal = 1000,
                                       double height = 1.4);

 private:
  GroundFilterParams p_;
  bool initialised_ = false;
  cv::Vec4d x_;
  cv::Matx44d P_;
  cv::Vec2d last_velocity_, acceleration_;
  double heading_ = 0;
  double since_correct_ = 0;  // s of prediction since the last measurement (for the acceleration)
};

}  // namespace ppd::track
