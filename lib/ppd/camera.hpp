// Pinhole camera on a car, and the ground-plane homography it implies (paper 4.2).
//
// Frames: the camera frame is OpenCV's (x right, y down, z forward). The ego
// frame lies on the road under the camera: X lateral (right), Z forward, in
// metres. The camera is `height` metres above the road and pitched down by
// `pitch` radians (positive looks at the road).
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace ppd {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  // Square pixels, principal point at the centre, horizontal field of view in degrees.
  static Intrinsics fromHorizontalFov(int width, int height, double hfov_deg);
  // The same camera for an image resized to width x height.
  Intrinsics scaledTo(int width, int height) const;
  cv::Matx33d matrix() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  bool valid() const { return fx > 0 && fy > 0 && width > 0 && height > 0; }
};

struct CameraMount {
  double height = 1.4;  // metres above the road
  double pitch = 0.0;   // radians, positive down
};

// Maps image points to ground points in the ego frame and back, for a flat road.
class GroundPlane {
 public:
  GroundPlane() = default;
  GroundPlane(const Intrinsics& k, const CameraMount& mount);
  // From an image->ground homography (for example one estimated from measured points).
  explicit GroundPlane(const cv::Matx33d& image_to_ground);
  // Estimated from four or more pixels and the measured ground points (X
  // lateral, Z forward, metres) seen there: least squares over all of them
  // (cv::findHomography). `rms_m`, if given, receives the RMS distance on the
  // ground between the measured points and the mapped pixels. Throws
  // std::invalid_argument for fewer than four or degenerate points.
  static GroundPlane fromCorrespondences(const std::vector<cv::Point2d>& pixels,
                                         const std::vector<cv::Point2d>& ground, double* rms_m = nullptr);
  // The same road seen in frames resized from `from` to `to`.
  GroundPlane scaled(cv::Size from, cv::Size to) const;

  // Ground point (X lateral, Z forward) seen at pixel (u, v); nothing at or above the horizon.
  std::optional<cv::Point2d> imageToGround(const cv::Point2d& pixel) const;
  // Pixel where ground point (X, Z) is seen; nothing behind the camera.
  std::optional<cv::Point2d> groundToImage(const cv::Point2d& ground) const;

  const cv::Matx33d& imageToGroundMatrix() const { return image_to_ground_; }
  const cv::Matx33d& groundToImageMatrix() const { return ground_to_image_; }
  // Image row of the horizon at column u (a line for a rolled camera).
  double horizonRow(double u) const;

 private:
  cv::Matx33d image_to_ground_ = cv::Matx33d::eye();
  cv::Matx33d ground_to_image_ = cv::Matx33d::eye();
};

}  // namespace ppd
