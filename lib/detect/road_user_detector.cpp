#include "ppd/detect/road_user_detector.hpp"

#include <algorithm>

namespace ppd::det {

RoadUserDetector::RoadUserDetector(const RoadUserParams& p) : params_(p) {
  if (p.backend == Backend::Dnn) {
    dnn_ = std::make_unique<DnnDetector>(p.dnn);
    name_ = dnnFamilyName(dnn_->family());
  } else {
    people_ = std::make_unique<HogDetector>(
        p.backend == Backend::HogDaimler ? HogWindowModel::daimler() : HogWindowModel::dalalTriggs(), p.hog);
    name_ = people_->model().name;
    if (!p.vehicle_model.empty()) {
      // Vehicles are searched on a coarser scale ladder: their boxes are
      // wider than people's, and the verifier settles the fit.
      HogSearch vs = p.hog;
      vs.scale_step = std::max(vs.scale_step, 1.1);
      vehicles_ = std::make_unique<HogDetector>(HogWindowModel::load(p.vehicle_model), vs);
      name_ += "+" + vehicles_->model().name;
    }
  }
}

void RoadUserDetector::detect(const cv::Mat& bgr, const cv::Mat& gray, const GroundPlane* road,
                              std::vector<Detection>& out) {
  out.clear();
  rejected_ = 0;
  const cv::Size size = gray.empty() ? bgr.size() : gray.size();
  if (size.area() == 0) return;
  // The constraint's row table is rebuilt only when the road changes.
  if (road && (road->imageToGroundMatrix() != constraint_h_ || size != constraint_size_)) {
    constraint_ = GroundConstraint(*road, size);
    constraint_h_ = road->imageToGroundMatrix();
    constraint_size_ = size;
  }
  const GroundConstraint* constraint = road && params_.geometry ? &constraint_ : nullptr;
  if (dnn_) {
    // The second, magnified look goes to where the road meets the horizon.
    const cv::Point2f focus = road && constraint_.valid()
                                  ? cv::Point2f(0.5f * float(size.width), float(constraint_.horizonRow()))
                                  : cv::Point2f(-1, -1);
    dnn_->detect(bgr, out, focus);
  } else {
    people_->detect(gray, constraint, out);
    if (vehicles_) vehicles_->detect(needsColour() ? bgr : gray, constraint, out);
  }
  if (constraint) {
    const std::size_t before = out.size();
    out.erase(std::remove_if(out.begin(), out.end(),
                             [&](const Detection& d) { return !constraint->plausible(d.box, d.object_class); }),
              out.end());
    rejected_ = int(before - out.size());
  }
  if (road)
    for (Detection& d : out) {
      const auto g = constraint_.groundPoint(d.box);
      d.has_ground = bool(g);
      if (g) d.ground = *g;
    }
}

}  // namespace ppd::det
