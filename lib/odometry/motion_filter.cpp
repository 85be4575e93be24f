#include "ppd/odometry/motion_filter.hpp"

namespace ppd::odo {

void MotionFilter::push(double t, double dt, double distance, double yaw, bool stationary, bool measured) {
  yaw_total_ += yaw;
  if (stationary) {
    speed_ = accel_ = yaw_rate_ = 0;
  } else if (measured && dt > 0) {
    speed_ = distance / dt;
  }
  // Unmeasured steps keep the last speed; they still enter the window.
  ring_[head_] = {t, speed_, yaw_total_};
  head_ = (head_ + 1) % kCap;
  if (size_ < kCap) size_++;
  // Least-squares slopes of speed and yaw over the samples within the window.
  double n = 0, st = 0, sv = 0, sy = 0, stt = 0, stv = 0, sty = 0;
  for (std::size_t k = 0; k < size_; k++) {
    const Sample& s = ring_[(head_ + kCap - 1 - k) % kCap];
    if (t - s.t > window_ + 1e-9) break;
    const double x = s.t - t;
    n++;
    st += x;
    sv += s.speed;
    sy += s.yaw;
    stt += x * x;
    stv += x * s.speed;
    sty += x * s.yaw;
  }
  const double den = n * stt - st * st;
  if (n >= 3 && den > 1e-12 && !stationary) {
    accel_ = (n * stv - st * sv) / den;
    yaw_rate_ = (n * sty - st * sy) / den;
  } else if (!stationary) {
    accel_ = 0;
    yaw_rate_ = dt > 0 ? yaw / dt : 0;
  }
}

}  // namespace ppd::odo
