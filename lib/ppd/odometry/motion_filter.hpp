// Speed, acceleration and yaw rate from per-frame odometry steps, for the
// event component. Speed and longitudinal acceleration come from a
// constant-acceleration Kalman filter over the per-step speeds: a single
// step's length is noisy (a few percent at 30 fps, where the baseline is
// short), a car's speed is not, and braking must show without lag. Yaw rate
// is a least-squares slope over a short window. A stationary car reads
// exactly zero. Timestamps, not frame counts.
//
// A step beyond `gate_sigma` of the prediction is held, not believed at
// once: a coded video's keyframe shifts every feature of a still scene a
// little, and one such step (7 cm in 1/15 s from a standstill: 3 g) broke a
// long stop in two. The next step decides: if it agrees with the held one,
// both are applied in order, as if never held (a car moving off, seen one
// frame late); if it agrees with the prediction without the held one, that
// one is dropped; if neither, the filter restarts from the steps.
#pragma once

#include <array>
#include <cstddef>

namespace ppd::odo {

struct MotionFilterParams {
  double window_s = 0.4;        // yaw-rate window
  double jerk = 2.0;            // m/s³: how fast acceleration may change (white-jerk spectral density)
  double step_noise = 0.1;      // relative noise of one step's speed (measured 3-10 % at 30 fps)
  double min_speed_noise = 0.1; // m/s: floor of that noise at low speed
  double gate_sigma = 4.0;      // innovation, in standard deviations, beyond which a step is held
  // A moving car's speed cannot change faster than this (hard braking is
  // 8-10 m/s²): steps that would need more are not the car's, unless they
  // keep saying so for `implausible_frames` (the filter was wrong, it starts
  // again from them). On a freeway clip a view of the road matching a lane
  // line's ridge read 1.4 m/s at 27 m/s for three frames.
  double max_accel = 15.0;      // m/s²
  double moving_speed = 3.0;    // m/s: from below it (moving off) a step is not judged so
  int implausible_frames = 8;
};

class MotionFilter {
 public:
  explicit MotionFilter(const MotionFilterParams& p = MotionFilterParams()) : p_(p) {}

  // A step that advanced the car `advance` metres (negative: backwards, which
  // reads as slowing down: the car does not reverse in this model) and turned
  // it `yaw` radians, over the `dt` seconds ending at `t`.
  void push(double t, double dt, double advance, double yaw, bool stationary, bool measured);

  double speed() const { return state_.speed; }  // m/s
  double accel() const { return state_.accel; }  // m/s²
  double yawRate() const { return yaw_rate_; }   // rad/s, positive right

 private:
  struct Sample {
    double t, yaw;  // yaw accumulated since the filter started
  };
  static constexpr std::size_t kCap = 256;  // a window of samples without allocation
  MotionFilterParams p_;
  std::array<Sample, kCap> ring_{};
  std::size_t head_ = 0, size_ = 0;
  struct State {
    double speed = 0, accel = 0;
    double P[2][2] = {{0, 0}, {0, 0}};  // covariance of (speed, accel)
  };
  void predict(State& x, double dt) const;
  double noise(const State& x, double z) const;  // of a step's speed z
  bool withinGate(const State& x, double z) const;
  bool plausible(const State& predicted, double z, double dt) const;
  void update(State& x, double z) const;
  void start(double z);

  State state_;
  bool initialised_ = false;
  bool holding_ = false;  // a step beyond the gate waits for the next one
  State before_held_;     // the prediction the held step was tested against
  double held_speed_ = 0;
  int implausible_ = 0;   // implausible steps in a row
  double yaw_rate_ = 0, yaw_total_ = 0;
};

}  // namespace ppd::odo
