#include "ppd/detect/road_user_detector.hpp"

#include "ppd/profile.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::det {

namespace {

// Erases the detections `drop` says, returning how many went.
template <class Drop>
int dropIf(std::vector<Detection>& v, Drop drop) {
  const std::size_t before = v.size();
  v.erase(std::remove_if(v.begin(), v.end(), drop), v.end());
  return int(before - v.size());
}

}  // namespace

RoadUserDetector::RoadUserDetector(const RoadUserParams& p) : params_(p) {
  if (p.backend == Backend::Dnn) {
    dnn_ = std::make_unique<DnnDetector>(p.dnn);
    name_ = dnnFamilyName(dnn_->family());
  } else {
    HogWindowModel people = p.backend == Backend::HogDaimler ? HogWindowModel::daimler() : HogWindowModel::dalalTriggs();
    if (!std::isnan(p.people_threshold)) people.threshold = p.people_threshold;
    people_ = std::make_unique<HogDetector>(people, p.hog);
    name_ = people_->model().name;
    if (!p.vehicle_model.empty()) {
      // Vehicles are searched on a coarser scale ladder: their boxes are
      // wider than people's, and the verifier settles the fit.
      HogSearch vs = p.hog;
      vs.scale_step = std::max(vs.scale_step, 1.1);
      vehicles_ = std::make_unique<HogDetector>(HogWindowModel::load(p.vehicle_model), vs);
      people_->shareGrids(&grids_);
      vehicles_->shareGrids(&grids_);
      name_ += "+" + vehicles_->model().name;
    }
  }
  if (p.verify_pedestrians) verifier_ = std::make_unique<InpaintingVerifier>(p.inpainting);
}

void RoadUserDetector::setProfile(StageProfile* profile) {
  profile_ = profile;
  if (dnn_) dnn_->setProfile(profile);
}

void RoadUserDetector::detect(const cv::Mat& bgr, const cv::Mat& gray, const GroundPlane* road,
                              std::vector<Detection>& out) {
  out.clear();
  rejected_ = verified_ = rejected_inpainting_ = 0;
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
    grids_.reset();
    {
      StageTimer t(profile_, "hog people");
      people_->detect(gray, constraint, out);
    }
    // The vehicles' first stage searches the grey frame on the people's
    // grids (same scales, same blocks; their rows hold the vehicles'), and
    // only the verifier sees colour. Measured on the rendered drives: vehicle
    // AP 0.286 on colour gradients, 0.306 on grey ones in its own strips,
    // 0.288 on the people's grids (docs/detection.md), at 9 ms less a frame.
    if (vehicles_) {
      StageTimer t(profile_, "hog vehicles");
      vehicles_->detect(gray, constraint, out, bgr);
      if (params_.vehicle_nested > 0) suppressNested(out, ObjectClass::Vehicle, params_.vehicle_nested);
    }
  }
  StageTimer check(profile_, "road check, inpainting, ground");
  if (constraint)
    rejected_ = dropIf(out, [&](const Detection& d) { return !constraint->plausible(d.box, d.object_class); });
  // After the road's cut: inpainting is the dearest step, so it sees only
  // what the cheap ones let through.
  if (verifier_) {
    const cv::Mat& image = bgr.empty() ? gray : bgr;
    rejected_inpainting_ = dropIf(out, [&](const Detection& d) {
      if (d.object_class != ObjectClass::Pedestrian) return false;
      verified_++;
      return !verifier_->keep(image, cv::Rect(d.box));
    });
  }
  if (road)
    for (Detection& d : out) {
      const auto g = constraint_.groundPoint(d.box, d.object_class, d.vehicle_type);
      d.has_ground = bool(g);
      if (g) d.ground = *g;
    }
}

}  // namespace ppd::det
