#include "ppd/camera.hpp"

#include <opencv2/calib3d.hpp>

#include <stdexcept>

#include <cmath>

namespace ppd {

Intrinsics Intrinsics::fromHorizontalFov(int width, int height, double hfov_deg) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * width / std::tan(0.5 * hfov_deg * CV_PI / 180.0);
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  return k;
}

Intrinsics Intrinsics::scaledTo(int w, int h) const {
  Intrinsics k = *this;
  const double sx = double(w) / width, sy = double(h) / height;
  k.fx *= sx;
  k.cx *= sx;
  k.fy *= sy;
  k.cy *= sy;
  k.width = w;
  k.height = h;
  return k;
}

GroundPlane::GroundPlane(const Intrinsics& k, const CameraMount& m) {
  // Ground point (X, Z) in camera coordinates, camera pitched down by p:
  //   x = X,  y = h cos p - Z sin p,  z = h sin p + Z cos p.
  const double s = std::sin(m.pitch), c = std::cos(m.pitch), h = m.height;
  const cv::Matx33d ground_to_camera(1, 0, 0,
                                     0, -s, h * c,
                                     0, c, h * s);
  ground_to_image_ = k.matrix() * ground_to_camera;
  image_to_ground_ = ground_to_image_.inv();
}

GroundPlane::GroundPlane(const cv::Matx33d& image_to_ground)
    : image_to_ground_(image_to_ground), ground_to_image_(image_to_ground.inv()) {
  // A homography is defined up to scale, sign included. Fix the sign so that a
  // point 10 m ahead has positive depth, which imageToGround relies on.
  if ((ground_to_image_ * cv::Vec3d(0, 10, 1))[2] < 0) {
    image_to_ground_ = -image_to_ground_;
    ground_to_image_ = -ground_to_image_;
  }
}

GroundPlane GroundPlane::fromCorrespondences(const std::vector<cv::Point2d>& pixels,
                                             const std::vector<cv::Point2d>& ground, double* rms_m) {
  if (pixels.size() != ground.size()) throw std::invalid_argument("as many pixels as ground points are needed");
  if (pixels.size() < 4) throw std::invalid_argument("at least four point pairs are needed");
  const cv::Mat H = cv::findHomography(pixels, ground, 0);
  if (H.empty()) throw std::invalid_argument("the points are degenerate (three or more on a line?)");
  const GroundPlane plane{cv::Matx33d(H)};
  if (rms_m) {
    double sq = 0;
    for (std::size_t i = 0; i < pixels.size(); i++) {
      const auto g = plane.imageToGround(pixels[i]);
      if (!g) throw std::invalid_argument("a point maps beyond the horizon: check the pairs");
      const cv::Point2d d = *g - ground[i];
      sq += d.dot(d);
    }
    *rms_m = std::sqrt(sq / double(pixels.size()));
  }
  return plane;
}

GroundPlane GroundPlane::scaled(cv::Size from, cv::Size to) const {
  // A pixel of the resized frame is S times one of the original.
  const cv::Matx33d S_inv(double(from.width) / to.width, 0, 0, 0, double(from.height) / to.height, 0, 0, 0, 1);
  return GroundPlane(image_to_ground_ * S_inv);
}

std::optional<cv::Point2d> GroundPlane::imageToGround(const cv::Point2d& p) const {
  const cv::Vec3d g = image_to_ground_ * cv::Vec3d(p.x, p.y, 1.0);
  // w is 1 / depth for ground points ahead; w <= 0 is at or above the horizon.
  if (!(g[2] > 1e-12)) return std::nullopt;
  return cv::Point2d(g[0] / g[2], g[1] / g[2]);
}

std::optional<cv::Point2d> GroundPlane::groundToImage(const cv::Point2d& q) const {
  const cv::Vec3d p = ground_to_image_ * cv::Vec3d(q.x, q.y, 1.0);
  if (!(p[2] > 1e-12)) return std::nullopt;
  return cv::Point2d(p[0] / p[2], p[1] / p[2]);
}

double GroundPlane::horizonRow(double u) const {
  // The horizon is where the ground->image map sends points at infinity: the
  // image line l with l . x = 0 for the third row of image_to_ground.
  const cv::Matx33d& m = image_to_ground_;
  if (std::abs(m(2, 1)) < 1e-15) return -INFINITY;
  return -(m(2, 0) * u + m(2, 2)) / m(2, 1);
}

}  // namespace ppd
