#include "ppd/odometry/motion_filter.hpp"

#include <algorithm>

namespace ppd::odo {

void MotionFilter::push(double t, double dt, double distance, double yaw, bool stationary, bool measured) {
  yaw_total_ += yaw;
  if (stationary) {
    // Standing still is measured exactly (no flow): certain zero.
    speed_ = accel_ = yaw_rate_ = 0;
    P_[0][0] = P_[0][1] = P_[1][0] = 0;
    P_[1][1] = 1.0;  // acceleration on moving off is unknown
    initialised_ = true;
  } else if (dt > 0) {
    if (initialised_) {
      // Predict with constant acceleration; white jerk as process noise.
      speed_ += accel_ * dt;
      const double q = p_.jerk * p_.jerk, dt2 = dt * dt;
      const double p00 = P_[0][0] + dt * (P_[1][0] + P_[0][1]) + dt2 * P_[1][1] + q * dt2 * dt / 3;
      const double p01 = P_[0][1] + dt * P_[1][1] + q * dt2 / 2;
      const double p11 = P_[1][1] + q * dt;
      P_[0][0] = p00;
      P_[0][1] = P_[1][0] = p01;
      P_[1][1] = p11;
    }
    if (measured) {
      const double z = distance / dt;
      if (!initialised_) {
        speed_ = z;
        accel_ = 0;
        const double r = std::max(p_.min_speed_noise, p_.step_noise * z);
        P_[0][0] = r * r;
        P_[0][1] = P_[1][0] = 0;
        P_[1][1] = 4.0;  // (2 m/s²)²
        initialised_ = true;
      } else {
        const double r = std::max(p_.min_speed_noise, p_.step_noise * std::max(z, speed_));
        const double s = P_[0][0] + r * r;
        const double k0 = P_[0][0] / s, k1 = P_[1][0] / s;
        const double innovation = z - speed_;
        speed_ += k0 * innovation;
        accel_ += k1 * innovation;
        const double p00 = (1 - k0) * P_[0][0], p01 = (1 - k0) * P_[0][1];
        const double p11 = P_[1][1] - k1 * P_[0][1];
        P_[0][0] = p00;
        P_[0][1] = P_[1][0] = p01;
        P_[1][1] = p11;
      }
      // A car does not reverse in this model: braking ends at zero.
      if (speed_ < 0) speed_ = 0;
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

}  // namespace ppd::odo
