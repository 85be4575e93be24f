// The camera from the video alone: focal length, horizon (pitch) and height
// above the road, for a dashcam whose owner knows none of them.
//
// What the video can tell, and what it cannot:
// - The horizon row is the lane lines' vanishing point, or the direction of
//   travel (the focus of expansion of a car driving along its road). Neither
//   needs the focal length.
// - The focal length shows only while the car turns. Driving straight, the
//   road's image motion is the same for every focal length once the horizon
//   is fixed (a forward step of s metres moves the reciprocal of a road
//   pixel's depth below the horizon by s/(f h), whatever f and h are), and so
//   is the scene's: a translation's flow fans out of the focus of expansion
//   alike, the depths absorbing the difference (two views of planar motion
//   leave the focal length open). A turn is a rotation of the road plane,
//   and in a bird's-eye view built with a focal length k times too small it
//   is no rotation but a shear: the far road moves sideways by k yaw a metre
//   ahead (A), the road on the right comes closer by yaw / k a metre aside
//   (C). Their ratio is k^2, whatever the yaw; the view's quadrants,
//   registered between frames, give both.
// - The height sets the metric scale, and no image motion gives it. The
//   lane's width does (3.5-3.75 m on a highway): lateral distances on the
//   road, in units of the camera height, need only the horizon.
// What was not measured keeps its prior, with the prior's uncertainty.
#pragma once

#include "ppd/camera.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::odo {

// How a road view was built: metres a column and a row, the road's distance
// at its bottom row, and the camera it assumed.
struct RoadViewGeometry {
  double lateral_step = 0, forward_step = 0, nearest = 0;
  double height = 0, focal = 0, horizon = 0;  // m, px, px (its image row)
};

struct SelfCalibrationParams {
  double prior_hfov_deg = 60.0;      // horizontal field of view assumed before the video says otherwise
  double prior_focal_sigma = 0.35;   // its uncertainty, in log focal length (about ±35 %)
  double prior_height = 1.4;         // m: a dashcam on a car's windscreen
  double prior_height_sigma = 0.2;   // m
  double lane_width = 3.6;           // m: highway lanes are 3.5-3.75 m
  double lane_width_sigma = 0.12;    // m
  double min_turn = 0.0015;          // rad: steps turning more than this are a turn's
  int min_turning_views = 20;        // turning views before the focal length is measured
  double min_view_response = 0.3;    // phase correlation peak of a turning view's near road
  double min_patch_response = 0.1;   // and of a patch of it
  int min_lane_views = 15;           // road views that saw both lane lines before the width counts
  double min_line_ratio = 15;        // a lane line's ridge against the road's median ridge
  double min_line_contrast = 3;      // grey levels: a lane line's ridge at least
  double focal_measured_sigma = 0.08;  // log focal length: below this the focal length is "measured"
};

// What is known of the camera now. `intrinsics` has square pixels and its
// principal point at the image centre.
struct CameraEstimate {
  Intrinsics intrinsics;
  CameraMount mount;            // height (m) and pitch to the road (rad, positive down)
  double horizon_row = 0;       // px: where the road's direction of travel is seen
  double focal_sigma = 0;       // relative (0.05: ±5 %)
  double height_sigma = 0;      // m
  double pitch_sigma = 0;       // rad
  bool focal_measured = false;  // from turns; else the prior
  bool height_measured = false; // from the lane width; else the prior
  bool pitch_measured = false;  // from the lane lines or the direction of travel; else level
  bool horizon_from_lanes = false;  // the lane lines' vanishing point
  double turned = 0;            // rad of turning that the focal length was measured over
  int turning_views = 0;        // road views it was measured on
  int lane_views = 0;           // road views that saw both lane lines
  int steps = 0;                // steps that measured the horizon
};

class SelfCalibration {
 public:
  SelfCalibration(cv::Size image, const SelfCalibrationParams& params = SelfCalibrationParams());

  // The direction of travel of one step, as the image row of its vanishing
  // point (the horizon for a car driving along the road).
  void addHorizon(double row);
  // A bird's-eye view of the road ahead (8-bit, camera column in the
  // middle, far rows at the top, black outside the picture), as the
  // odometry built it, and the step's yaw (rad, as the odometry measured it
  // with its focal length: its size says whether the car turned). Its two
  // lane lines give the height, its shear between frames in a turn the
  // focal length.
  void addRoadView(const cv::Mat& view, const RoadViewGeometry& geometry, double yaw);

  CameraEstimate estimate() const;
  const SelfCalibrationParams& params() const { return p_; }
  void reset();

 private:
  void addLaneHorizon(double row);
  double horizonRow(double* sigma, bool* from_lanes) const;
  void measureShear(const cv::Mat& prev, const cv::Mat& cur, const RoadViewGeometry& g, double yaw);
  void measureLaneWidth(const cv::Mat& view, const RoadViewGeometry& g);

  SelfCalibrationParams p_;
  cv::Size image_;
  // The horizon samples, as a histogram of half-pixel bins over three image heights.
  std::vector<int> horizon_bins_, lane_horizon_bins_;  // of the travel, of the lane lines
  int horizon_count_ = 0, lane_horizon_count_ = 0;
  // Least squares of C = -A / f^2 + b D over the views (A = a f, C = c / f
  // for the view's shears a and c under its focal length f, D = its forward
  // step / f): the normal equations' sums, and that of C^2.
  cv::Matx22d shear_normal_ = cv::Matx22d::zeros();
  cv::Vec2d shear_rhs_{0, 0};
  double shear_cc_ = 0;
  int shear_views_ = 0, turning_views_ = 0;
  double turned_ = 0;
  cv::Mat prev_view_, prev_f_, cur_f_, window_, whole_window_;
  RoadViewGeometry prev_geometry_;
  // The camera heights the lane width gave, one a view, as a histogram of
  // centimetre bins from 0 to 4 m.
  std::vector<int> height_bins_;
  int lane_views_ = 0;
  // Scratch for the lane lines, kept between views.
  std::vector<float> profile_, sorted_;
  std::vector<int> valid_;
};

}  // namespace ppd::odo
