// The ego motion of a stream of frames: visual odometry, then the motion
// filter's speed and derivatives, as one value per frame. This is what
// ppdodometry attaches; tools and tests use it to get the element's numbers
// without a pipeline.
#pragma once

#include "ppd/odometry/motion_filter.hpp"
#include "ppd/odometry/visual_odometry.hpp"

namespace ppd::odo {

struct EgoMotion {
  OdometryStep step;             // what this frame's odometry measured
  double x = 0, y = 0, z = 0;    // m, relative to the first frame (right, down, forward)
  double yaw = 0, pitch = 0, roll = 0;  // rad: attitude R = Ry(yaw) Rx(-pitch) Rz(roll)
  double speed = 0;              // m/s
  double accel_long = 0;         // m/s²
  double accel_lat = 0;          // m/s², positive right
  double yaw_rate = 0;           // rad/s, positive right
  double quality = 0;            // 0 (no estimate) to 1
  double road_pitch = 0;         // rad: the camera's pitch to the road, learnt from the motion
};

// Yaw (positive right), pitch (positive nose down) and roll (positive
// clockwise seen from behind) of a camera rotation, R = Ry(yaw) Rx(-pitch) Rz(roll).
void attitudeAngles(const cv::Matx33d& R, double& yaw, double& pitch, double& roll);
cv::Matx33d attitudeMatrix(double yaw, double pitch, double roll);

class EgoMotionEstimator {
 public:
  explicit EgoMotionEstimator(const OdometryParams& params, const MotionFilterParams& filter = MotionFilterParams());

  // The next frame (8-bit grey, the calibrated size), `dt` seconds after the last.
  EgoMotion process(const cv::Mat& gray, double dt);
  void reset();
  // A gap in the video: the next frame starts a new chain of measurements
  // from the current pose, and the speed filter starts again (the speed
  // after the gap is measured, not predicted across it). The next process()
  // still takes the whole time since the last frame as `dt`.
  void gap();
  const VisualOdometry& odometry() const { return vo_; }
  // The odometry's stages' CPU time goes to `profile` (null: none).
  void setProfile(StageProfile* profile) { vo_.setProfile(profile); }

 private:
  VisualOdometry vo_;
  MotionFilter filter_;
  MotionFilterParams filter_params_;
  double t_ = 0;  // seconds since the first frame
  // A stream that starts while driving: until the road pitch has settled,
  // the steps' lengths drift with it (a freeway clip read 64 km/h rising to
  // 100 over 1 s), which the filter would take for an acceleration. Its
  // acceleration reads zero until then (at most kMaxWarmUp), and it starts
  // again from the settled steps. A standstill ends this at once: it
  // anchors the speed.
  static constexpr double kMaxWarmUp = 3.0;  // s
  bool warming_up_ = true;
};

}  // namespace ppd::odo
