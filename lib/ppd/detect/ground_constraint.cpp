#include "ppd/detect/ground_constraint.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::det {

HeightRange typicalHeight(ObjectClass c) {
  switch (c) {
    case ObjectClass::Pedestrian: return {1.0, 2.1};
    case ObjectClass::Cyclist: return {1.0, 2.3};
    case ObjectClass::Vehicle: return {1.0, 4.2};
    case ObjectClass::None: break;
  }
  return {0.0, 1e9};
}

double nominalWidth(ObjectClass c, VehicleType type) {
  if (c != ObjectClass::Vehicle) return 0;
  return type == VehicleType::Bus ? 2.5 : 1.8;
}

bool cutByFrameBottom(const cv::Rect2f& box, cv::Size frame) {
  return box.y + box.height >= frame.height - std::max(2.0, 0.025 * frame.height);
}

GroundConstraint::GroundConstraint(const GroundPlane& ground, cv::Size frame) : ground_(ground), frame_(frame) {
  const double u = 0.5 * frame.width;
  horizon_ = std::clamp(ground.horizonRow(u), 0.0, double(frame.height));
  pixels_per_metre_.assign(std::size_t(std::max(frame.height, 0)), 0.0f);
  for (int v = 0; v < frame.height; v++) {
    const auto a = ground.imageToGround({u - 0.5, v + 0.5}), b = ground.imageToGround({u + 0.5, v + 0.5});
    if (!a || !b) continue;
    const double metres = std::hypot(b->x - a->x, b->y - a->y);
    if (metres > 1e-9) pixels_per_metre_[std::size_t(v)] = float(1.0 / metres);
  }
}

double GroundConstraint::pixelsPerMetre(double row) const {
  if (pixels_per_metre_.empty()) return 0;
  const int v = std::clamp(int(std::floor(row)), 0, int(pixels_per_metre_.size()) - 1);
  return pixels_per_metre_[std::size_t(v)];
}

bool GroundConstraint::plausible(const cv::Rect2f& box, ObjectClass c, double slack) const {
  if (!valid()) return true;  // no road known: nothing to say
  const double bottom = box.y + box.height;
  // A box cut by the bottom of the frame has an unknown bottom: keep it.
  if (bottom >= frame_.height - 1) return true;
  const double ppm = pixelsPerMetre(bottom);
  if (ppm <= 0) return false;  // standing above the horizon: not on the road
  const HeightRange r = typicalHeight(c);
  const double metres = box.height / ppm;
  return metres >= r.min_m * (1 - slack) && metres <= r.max_m * (1 + slack);
}

std::optional<std::pair<int, int>> GroundConstraint::bottomRows(double pixels, const HeightRange& r) const {
  int first = -1, last = -1;
  for (int v = 0; v < int(pixels_per_metre_.size()); v++) {
    const double ppm = pixels_per_metre_[std::size_t(v)];
    if (ppm <= 0) continue;
    const double metres = pixels / ppm;
    if (metres >= r.min_m && metres <= r.max_m) {
      if (first < 0) first = v;
      last = v;
    }
  }
  if (first < 0) return std::nullopt;
  return std::make_pair(first, last);
}

std::optional<cv::Point2d> GroundConstraint::groundPoint(const cv::Rect2f& box, ObjectClass c,
                                                        VehicleType type) const {
  if (!valid()) return std::nullopt;
  const double u = box.x + 0.5 * box.width, bottom = box.y + box.height;
  const double margin = std::max(2.0, 0.012 * frame_.width);
  const double width_m = nominalWidth(c, type);
  const bool cut_below = cutByFrameBottom(box, frame_);
  const bool whole_across = box.x >= margin && box.x + box.width <= frame_.width - margin;
  if (cut_below && width_m > 0) {
    // Cut at a side as well, nothing says how near it is: no place rather
    // than the bottom row's, which is farther by an unknown amount (a car
    // moving off from 2 m ahead seemed to come at us as the first boxes
    // placed by its width followed those of its bottom row).
    if (!whole_across) return std::nullopt;
    // Pixels per metre grow linearly with the rows below the horizon on a
    // flat road: the last row's rate, carried on below the frame.
    const double last = frame_.height - 0.5, ppm_last = pixels_per_metre_.back();
    if (ppm_last > 0 && last > horizon_) {
      const double row = horizon_ + (box.width / width_m) * (last - horizon_) / ppm_last;
      if (row > bottom) return ground_.imageToGround({u, row});
    }
  }
  return ground_.imageToGround({u, bottom});
}

}  // namespace ppd::det
