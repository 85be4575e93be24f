// A detected road user in one frame, and what every detector shares: the
// COCO-to-road-user class map and non-maximum suppression.
#pragma once

#include "ppd/vocabulary.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::det {

using ppd::ObjectClass;
using ppd::VehicleType;

struct Detection {
  cv::Rect2f box;  // pixels of the frame given to the detector
  ObjectClass object_class = ObjectClass::None;
  VehicleType vehicle_type = VehicleType::None;
  float score = 0;  // 0 to 1
  bool has_ground = false;
  cv::Point2d ground;  // bottom centre on the road: X lateral, Z forward, metres (ego frame)
};

// The road user a COCO class id stands for: person, bicycle, car, motorbike,
// bus, truck (0, 1, 2, 3, 5, 7). False for every other class.
bool roadUserOfCocoClass(int coco_id, ObjectClass& object_class, VehicleType& vehicle_type);

// Greedy non-maximum suppression within each class: of boxes overlapping
// more than `iou`, the highest score stays. In place, best first.
void suppressOverlaps(std::vector<Detection>& detections, float iou);

float intersectionOverUnion(const cv::Rect2f& a, const cv::Rect2f& b);

// Non-maximum suppression of nested boxes of one class: a box that has at
// least `share` of its own area (or of the other's, whichever is smaller)
// inside a better box of `object_class` goes. IoU misses them: a window
// twice as large around a car overlaps it by IoU 0.25. Other classes and
// the order of what stays are untouched.
void suppressNested(std::vector<Detection>& detections, ObjectClass object_class, float share);

}  // namespace ppd::det
