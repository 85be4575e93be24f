#include "ppd/odometry/ego_motion.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::odo {

void attitudeAngles(const cv::Matx33d& R, double& yaw, double& pitch, double& roll) {
  // Row 1 of Ry(yaw) Rx(-pitch) Rz(roll) is (cos p sin r, cos p cos r, sin p);
  // column 2 is (sin y cos p, sin p, cos y cos p).
  pitch = std::asin(std::clamp(R(1, 2), -1.0, 1.0));
  roll = std::atan2(R(1, 0), R(1, 1));
  yaw = std::atan2(R(0, 2), R(2, 2));
}

cv::Matx33d attitudeMatrix(double yaw, double pitch, double roll) {
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
  const double cr = std::cos(roll), sr = std::sin(roll);
  const cv::Matx33d Ry(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
  const cv::Matx33d Rx(1, 0, 0, 0, cp, sp, 0, -sp, cp);  // Rx(-pitch)
  const cv::Matx33d Rz(cr, -sr, 0, sr, cr, 0, 0, 0, 1);
  return Ry * Rx * Rz;
}

EgoMotionEstimator::EgoMotionEstimator(const OdometryParams& params, const MotionFilterParams& filter)
    : vo_(params), filter_(filter), filter_params_(filter) {}

void EgoMotionEstimator::reset() {
  vo_.reset();
  filter_ = MotionFilter(filter_params_);
  t_ = 0;
  warming_up_ = true;
}

void EgoMotionEstimator::gap() {
  vo_.breakChain();
  filter_ = MotionFilter(filter_params_);
}

EgoMotion EgoMotionEstimator::process(const cv::Mat& gray, double dt) {
  EgoMotion m;
  m.step = vo_.process(gray, dt);
  t_ += dt;
  const OdometryStep& s = m.step;
  if (warming_up_ && s.valid) {
    if (s.stationary) {
      warming_up_ = false;
    } else if (vo_.roadPitchSettled() || t_ > kMaxWarmUp) {
      warming_up_ = false;
      filter_ = MotionFilter(filter_params_);
    }
  }
  filter_.push(t_, dt, s.advance, s.yaw, s.stationary, s.valid && s.scale_measured);
  const cv::Matx34d& P = vo_.pose();
  m.x = P(0, 3);
  m.y = P(1, 3);
  m.z = P(2, 3);
  attitudeAngles(P.get_minor<3, 3>(0, 0), m.yaw, m.pitch, m.roll);
  m.road_pitch = vo_.roadPitch();
  m.speed = filter_.speed();
  m.accel_long = warming_up_ ? 0.0 : filter_.accel();
  m.yaw_rate = filter_.yawRate();
  m.accel_lat = m.speed * m.yaw_rate;
  // Half trust when the scale was held from earlier frames; full trust needs
  // about a hundred inliers.
  m.quality = s.valid ? (s.scale_measured || s.stationary ? 1.0 : 0.5) * std::min(1.0, s.inliers / 100.0) : 0.0;
  return m;
}

}  // namespace ppd::odo
