// Speed, acceleration and yaw rate from per-frame odometry steps, for the
// event component. Speed and longitudinal acceleration come from a
// constant-acceleration Kalman filter over the per-step speeds: a single
// step's length is noisy (a few percent at 30 fps, where the baseline is
// short), a car's speed is not, and braking must show without lag. Yaw rate
// is a least-squares slope over a short window. A stationary car reads
// exactly zero. Timestamps, not frame counts.
#pragma once

#include <array>
#include <cstddef>

namespace ppd::odo {

struct MotionFilterParams {
  double window_s = 0.4;        // yaw-rate window
  double jerk = 2.0;            // m/s³: how fast acceleration may change (white-jerk spectral density)
  double step_noise = 0.1;      // relative noise of one step's speed (measured 3-10 % at 30 fps)
  double min_speed_noise = 0.1; // m/s: floor of that noise at low speed
};

class MotionFilter {
 public:
  explicit MotionFilter(const MotionFilterParams& p = MotionFilterParams()) : p_(p) {}

  // A step of `distance` metres and `yaw` radians over the `dt` seconds ending at `t`.
  void push(double t, double dt, double distance, double yaw, bool stationary, bool measured);

  double speed() const { return speed_; }        // m/s
  double accel() const { return accel_; }        // m/s²
  double yawRate() const { return yaw_rate_; }   // rad/s, positive right

 private:
  struct Sample {
    double t, yaw;  // yaw accumulated since the filter started
  };
  static constexpr std::size_t kCap = 256;  // a window of samples without allocation
  MotionFilterParams p_;
  std::array<Sample, kCap> ring_{};
  std::size_t head_ = 0, size_ = 0;
  bool initialised_ = false;
  double speed_ = 0, accel_ = 0, yaw_rate_ = 0, yaw_total_ = 0;
  double P_[2][2] = {{0, 0}, {0, 0}};  // covariance of (speed, accel)
};

}  // namespace ppd::odo
