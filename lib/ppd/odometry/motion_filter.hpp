// Speed, acceleration and yaw rate from per-frame odometry steps, for the
// event component: acceleration and yaw rate are least-squares slopes over a
// short window (derivatives of a noisy signal need more than two samples), and
// a stationary car reads exactly zero. Timestamps, not frame counts.
#pragma once

#include <array>
#include <cstddef>

namespace ppd::odo {

class MotionFilter {
 public:
  explicit MotionFilter(double window_s = 0.4) : window_(window_s) {}

  // A step of `distance` metres and `yaw` radians over the `dt` seconds ending at `t`.
  void push(double t, double dt, double distance, double yaw, bool stationary, bool measured);

  double speed() const { return speed_; }        // m/s
  double accel() const { return accel_; }        // m/s²
  double yawRate() const { return yaw_rate_; }   // rad/s, positive right

 private:
  struct Sample {
    double t, speed, yaw;  // yaw accumulated since the filter started
  };
  static constexpr std::size_t kCap = 256;  // a window of samples without allocation
  std::array<Sample, kCap> ring_{};
  std::size_t head_ = 0, size_ = 0;
  double window_;
  double speed_ = 0, accel_ = 0, yaw_rate_ = 0, yaw_total_ = 0;
};

}  // namespace ppd::odo
