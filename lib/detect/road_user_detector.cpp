#include "ppd/detect/road_user_detector.hpp"

#include <algorithm>

namespace ppd::det {

RoadUserDetector::RoadUserDetector(const RoadUserParams& p) : params_(p) {
  if (p.backend == Backend::Dnn) {
    dnn_ = std::make_unique<DnnDetector>(p.dnn);
  } else {
    HogParams hp = p.hog;
    hp.model = p.backend == Backend::HogDaimler ? HogModel::Daimler : HogModel::DalalTriggs;
    hog_ = std::make_unique<HogPeopleDetector>(hp);
  }
}

const char* RoadUserDetector::name() const {
  return dnn_ ? dnnFamilyName(dnn_->family()) : hog_->name();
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
  if (dnn_)
    dnn_->detect(bgr, out);
  else
    hog_->detect(gray, constraint, out);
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
