// What the road allows a detection to be (paper section 5.3): a road user
// stands on the road, so a box whose bottom is at image row v has a height
// in pixels that its real height fixes. From the ground homography alone:
// at row v one metre across the road spans p(v) pixels, and an upright
// object H metres tall spans about H p(v) pixels (square pixels, small pitch).
#pragma once

#include "ppd/camera.hpp"
#include "ppd/detect/detection.hpp"

#include <optional>
#include <vector>

namespace ppd::det {

struct HeightRange {
  double min_m = 0, max_m = 0;
};

// Width of a road user's face seen from behind, m: 1.8 for a car (also one
// called a truck: COCO detectors call near cars trucks), 2.5 for a bus; 0
// for anything else (not placed by its width).
double nominalWidth(ObjectClass c, VehicleType type);

// Whether `box` reaches the bottom of a `frame`-sized picture, the object
// going on below it: within 2.5 % of the height, as detectors end such
// boxes a little short of the last row (YOLOX: rows 706-717 of 720).
bool cutByFrameBottom(const cv::Rect2f& box, cv::Size frame);

// Real heights of road users: pedestrians 1.0-2.1 m, cyclists 1.0-2.3 m,
// vehicles 1.0-4.2 m (a sports car to a lorry).
HeightRange typicalHeight(ObjectClass c);

class GroundConstraint {
 public:
  GroundConstraint() = default;
  // The road of frames of `frame` size, as `ground` maps them.
  GroundConstraint(const GroundPlane& ground, cv::Size frame);

  bool valid() const { return !pixels_per_metre_.empty(); }
  // Pixels per metre for an object standing at image row `row`; 0 at or above the horizon.
  double pixelsPerMetre(double row) const;
  // The horizon row at the image centre (the frame's top when it is above it).
  double horizonRow() const { return horizon_; }
  // Whether `box` can be a road user of class `c` standing on the road: its
  // height within the class's range at its bottom row, with `slack` (0.3:
  // a quarter either way for loose boxes).
  bool plausible(const cv::Rect2f& box, ObjectClass c, double slack = 0.3) const;
  // Rows [first, last] where the bottom of an object `pixels` tall can be
  // when it is `range` metres tall; empty when nowhere.
  std::optional<std::pair<int, int>> bottomRows(double pixels, const HeightRange& range) const;
  // The bottom centre of `box` on the road (X lateral, Z forward, metres).
  // A vehicle closer than the frame's bottom row shows no wheels: its
  // box ends at the frame's edge, which stands for a place farther than it
  // is (4.3 m ahead of a camera 1.4 m up with a 60° field, however close
  // the car comes). Such a box, whole across, is placed by its width
  // instead: `nominalWidth` metres across (1.8 m for a car) spans its
  // width in pixels at one row of the road, below the frame; never farther
  // than the frame's bottom row. A vehicle box cut below and at a side has
  // no road point.
  std::optional<cv::Point2d> groundPoint(const cv::Rect2f& box, ObjectClass c = ObjectClass::None,
                                         VehicleType type = VehicleType::None) const;

 private:
  GroundPlane ground_;
  cv::Size frame_;
  double horizon_ = 0;
  std::vector<float> pixels_per_metre_;  // per image row
};

}  // namespace ppd::det
