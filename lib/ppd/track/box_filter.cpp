#include "ppd/track/box_filter.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::track {

BoxFilter::BoxFilter(const cv::Rect2f& box, const BoxFilterParams& p) : p_(p) {
  const double z[4] = {box.x + box.width / 2.0, box.y + box.height / 2.0, box.width, box.height};
  const double h = std::max(1.0, double(box.height));
  for (int k = 0; k < 4; k++) {
    axes_[k].value = z[k];
    axes_[k].vv = std::pow(p_.measurement_noise * h, 2);
    axes_[k].rr = std::pow(p_.initial_rate * h, 2);
  }
}

double BoxFilter::scale() const { return std::max(1.0, axes_[kH].value); }

void BoxFilter::Axis::predict(double dt, double q) {
  value += rate * dt;
  // P = F P F' + Q, F = [1 dt; 0 1], Q = q [dt³/3 dt²/2; dt²/2 dt].
  vv += 2 * dt * vr + dt * dt * rr + q * dt * dt * dt / 3;
  vr += dt * rr + q * dt * dt / 2;
  rr += q * dt;
}

void BoxFilter::Axis::correct(double z, double r) {
  const double s = vv + r;
  const double kv = vv / s, kr = vr / s;
  const double innovation = z - value;
  value += kv * innovation;
  rate += kr * innovation;
  // P = (I - K H) P, H = [1 0].
  rr -= kr * vr;
  vr -= kr * vv;
  vv -= kv * vv;
}

void BoxFilter::predict(double dt) {
  if (dt <= 0) return;
  const double q = std::pow(p_.accel_noise * scale(), 2);
  for (Axis& a : axes_) a.predict(dt, q);
}

void BoxFilter::correct(const cv::Rect2f& box) {
  const double z[4] = {box.x + box.width / 2.0, box.y + box.height / 2.0, box.width, box.height};
  const double r = std::pow(p_.measurement_noise * std::max(1.0f, box.height), 2);
  for (int k = 0; k < 4; k++) axes_[k].correct(z[k], r);
}

cv::Rect2f BoxFilter::box() const {
  const double w = std::max(1.0, axes_[kW].value), h = std::max(1.0, axes_[kH].value);
  return cv::Rect2f(float(axes_[kX].value - w / 2), float(axes_[kY].value - h / 2), float(w), float(h));
}

}  // namespace ppd::track
