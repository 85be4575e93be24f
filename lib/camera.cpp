#include "ppd/camera.hpp"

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
