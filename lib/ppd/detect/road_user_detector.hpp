// The detection step of a frame, as ppddetect runs it: a backend (HOG people
// detectors or a DNN), the road's constraints on what can stand where, and
// each detection's place on the road.
#pragma once

#include "ppd/camera.hpp"
#include "ppd/detect/dnn_detector.hpp"
#include "ppd/detect/ground_constraint.hpp"
#include "ppd/detect/hog_detector.hpp"
#include "ppd/detect/inpainting_verifier.hpp"

#include <limits>
#include <memory>
#include <vector>

namespace ppd::det {

enum class Backend { HogDalalTriggs, HogDaimler, Dnn };

struct RoadUserParams {
  Backend backend = Backend::HogDalalTriggs;
  DnnParams dnn;       // for Backend::Dnn
  HogSearch hog;       // for the HOG backends
  // For the HOG backends: the people model's SVM margin a window needs; NaN:
  // the model's own (0 Dalal-Triggs, 1 Daimler). Lower finds more, wrongly too.
  double people_threshold = std::numeric_limits<double>::quiet_NaN();
  // For the HOG backends: a vehicle model (ppd-train-detector); empty: pedestrians only.
  std::string vehicle_model;
  // For the HOG vehicle model: a vehicle box with at least this share of
  // the smaller box inside a better vehicle box goes (suppressNested). Its
  // window's scale ladder puts boxes 60 to 120 px wide on one car, nested,
  // and the tracker took the car's box from a different one each frame
  // (issue 24: real dashcam clips). 0: off.
  float vehicle_nested = 0.7f;
  bool geometry = true;  // search and keep only what can stand on the road
  // The paper's inpainting verification of every pedestrian candidate that
  // the road allows (any backend); `inpainting.threshold` decides.
  bool verify_pedestrians = false;
  InpaintingParams inpainting;
};

class RoadUserDetector {
 public:
  // Throws std::runtime_error when the backend cannot start (a bad model file).
  explicit RoadUserDetector(const RoadUserParams& params);

  // Whether detect() needs the colour frame (else only the grey one). The
  // inpainting verification does: in grey, rendered pedestrians look like
  // their background and most would be lost (docs/detection.md).
  bool needsColour() const { return params_.backend == Backend::Dnn || vehicles_ || verifier_; }
  const char* name() const { return name_.c_str(); }

  // Road users in a frame: `bgr` (CV_8UC3; may be empty when !needsColour())
  // and `gray` (CV_8UC1), both the same size. `road`, when given, maps that
  // frame's pixels to the road. The inpainting verification works on `bgr`
  // when given, else on `gray`.
  void detect(const cv::Mat& bgr, const cv::Mat& gray, const GroundPlane* road, std::vector<Detection>& out);
  // Detections of the last frame dropped as impossible on the road.
  int rejectedByGeometry() const { return rejected_; }
  // Pedestrian candidates of the last frame the inpainting verification
  // looked at, and dropped as background.
  int verified() const { return verified_; }
  int rejectedByInpainting() const { return rejected_inpainting_; }
  // Each stage's CPU time goes to `profile` from now on (null: none).
  void setProfile(StageProfile* profile);

 private:
  RoadUserParams params_;
  std::unique_ptr<DnnDetector> dnn_;
  std::unique_ptr<HogDetector> people_, vehicles_;
  HogFrameGrids grids_;  // the people's block grids, which the vehicles' first stage reuses
  std::string name_;
  GroundConstraint constraint_;
  cv::Matx33d constraint_h_ = cv::Matx33d::zeros();
  cv::Size constraint_size_;
  int rejected_ = 0;
  std::unique_ptr<InpaintingVerifier> verifier_;
  int verified_ = 0, rejected_inpainting_ = 0;
  StageProfile* profile_ = nullptr;
};

}  // namespace ppd::det
