#include "ppd/odometry/motion_filter.hpp"

#include <algorithm>

namespace ppd::odo {

void MotionFilter::push(double t, double dt, double advance, double yaw, bool stationary, bool measured) {
  yaw_total_ += yaw;
  if (stationary) {
    // Standing still is measured exactly (no flow): certain zero.
    state_ = State();
    state_.P[1][1] = 1.0;  // acceleration on moving off is unknown
    initialised_ = true;
    holding_ = false;
    implausible_ = 0;
  } else if (dt > 0) {
    if (initialised_) predict(state_, dt);
    const double z = measured ? advance / dt : 0;
    if (measured && initialised_ && !plausible(state_, z, dt)) {
      // Not the car's: predicted on, unless the steps insist.
      if (++implausible_ < p_.implausible_frames) measured = false;
    } else {
      implausible_ = 0;
    }
    if (measured) {
      if (!initialised_) {
        start(z);
      } else if (implausible_ >= p_.implausible_frames) {
        start(z);
        implausible_ = 0;
      } else if (holding_) {
        // The held step was real if this one follows from it.
        State with_held = before_held_;
        update(with_held, held_speed_);
        predict(with_held, dt);
        holding_ = false;
        if (withinGate(with_held, z)) {
          state_ = with_held;
          update(state_, z);
        } else if (withinGate(state_, z)) {
          update(state_, z);
        } else {
          start(z);
        }
      } else if (withinGate(state_, z)) {
        update(state_, z);
      } else {
        holding_ = true;
        before_held_ = state_;
        held_speed_ = z;
      }
      // A car does not reverse in this model: braking ends at zero.
      if (state_.speed < 0) state_.speed = 0;
    } else {
      holding_ = false;  // a step without a scale between: the held one stays unused
    }
  }
  // Yaw rate: least-squares slope of the accumulated yaw over the window.
  ring_[head_] = {t, yaw_total_};
  head_ = (head_ + 1) % kCap;
  if (size_ < kCap) size_++;
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t k = 0; k < size_; k++) {
    const Sample& s = ring_[(head_ + kCap - 1 - k) % kCap];
    if (t - s.t > p_.window_s + 1e-9) break;
    const double x = s.t - t;
    n++;
    st += x;
    sy += s.yaw;
    stt += x * x;
    sty += x * s.yaw;
  }
  const double den = n * stt - st * st;
  if (stationary)
    yaw_rate_ = 0;
  else if (n >= 3 && den > 1e-12)
    yaw_rate_ = (n * sty - st * sy) / den;
  else
    yaw_rate_ = dt > 0 ? yaw / dt : 0;
}

void MotionFilter::predict(State& x, double dt) const {
  // Constant acceleration; white jerk as process noise.
  x.speed += x.accel * dt;
  const double q = p_.jerk * p_.jerk, dt2 = dt * dt;
  const double p00 = x.P[0][0] + dt * (x.P[1][0] + x.P[0][1]) + dt2 * x.P[1][1] + q * dt2 * dt / 3;
  const double p01 = x.P[0][1] + dt * x.P[1][1] + q * dt2 / 2;
  const double p11 = x.P[1][1] + q * dt;
  x.P[0][0] = p00;
  x.P[0][1] = x.P[1][0] = p01;
  x.P[1][1] = p11;
}

bool MotionFilter::plausible(const State& predicted, double z, double dt) const {
  // From a standstill anything goes: the car moving off, seen a frame late,
  // or a still frame the flow took for one.
  if (predicted.speed < p_.moving_speed) return true;
  // One step's own noise on top of what the car could have done.
  return std::abs(z - predicted.speed) <= p_.max_accel * dt + p_.gate_sigma * noise(predicted, z);
}

double MotionFilter::noise(const State& x, double z) const {
  return std::max(p_.min_speed_noise, p_.step_noise * std::max(z, x.speed));
}

bool MotionFilter::withinGate(const State& x, double z) const {
  const double r = noise(x, z), innovation = z - x.speed;
  return innovation * innovation <= p_.gate_sigma * p_.gate_sigma * (x.P[0][0] + r * r);
}

void MotionFilter::update(State& x, double z) const {
  const double r = noise(x, z);
  const double s = x.P[0][0] + r * r;
  const double k0 = x.P[0][0] / s, k1 = x.P[1][0] / s;
  const double innovation = z - x.speed;
  x.speed += k0 * innovation;
  x.accel += k1 * innovation;
  const double p00 = (1 - k0) * x.P[0][0], p01 = (1 - k0) * x.P[0][1];
  const double p11 = x.P[1][1] - k1 * x.P[0][1];
  x.P[0][0] = p00;
  x.P[0][1] = x.P[1][0] = p01;
  x.P[1][1] = p11;
}

void MotionFilter::start(double z) {
  state_ = State();
  state_.speed = z;
  // A drive's first steps are its least sure (the road's pitch is still
  // being learnt: a dashcam clip's first step read 70 km/h at 105): three
  // steps' noise, so that the next steps can pull it.
  const double r = 3 * noise(state_, z);
  state_.P[0][0] = r * r;
  state_.P[1][1] = 4.0;  // (2 m/s²)²
  initialised_ = true;
  holding_ = false;
}

}  // namespace ppd::odo
