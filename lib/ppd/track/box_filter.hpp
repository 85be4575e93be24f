// Kalman filter of an image box: constant velocity of the centre, the width
// and the height, each driven by white acceleration. Noise is proportional
// to the box height (a far pedestrian's box jitters by fewer pixels than a
// near one's; height is the steadiest size cue of an upright road user), so
// one set of parameters serves every distance. Under this model the four
// coordinates are independent: four filters of (value, rate) are exactly the
// 8-state filter, at a fraction of the cost. Time in seconds.
#pragma once

#include <opencv2/core.hpp>

#include <array>

namespace ppd::track {

struct BoxFilterParams {
  double accel_noise = 0.4;        // white-acceleration spectral density, box heights / s^1.5
  double measurement_noise = 0.07;  // std of a detected coordinate, box heights
  double initial_rate = 1.0;        // std of the unknown rate of a new box, box heights / s
};

class BoxFilter {
 public:
  BoxFilter() = default;
  BoxFilter(const cv::Rect2f& box, const BoxFilterParams& p);

  void predict(double dt);
  void correct(const cv::Rect2f& box);

  // Width and height at least one pixel, whatever a long coast extrapolated.
  cv::Rect2f box() const;
  cv::Point2f centreVelocity() const { return {float(axes_[0].rate), float(axes_[1].rate)}; }  // px/s

 private:
  // One coordinate: value, rate and their covariance.
  struct Axis {
    double value = 0, rate = 0;
    double vv = 0, vr = 0, rr = 0;
    void predict(double dt, double q);
    void correct(double z, double r);
  };
  enum { kX, kY, kW, kH };  // centre x, centre y, width, height
  double scale() const;     // the height the noise is proportional to

  BoxFilterParams p_;
  std::array<Axis, 4> axes_{};
};

}  // namespace ppd::track
