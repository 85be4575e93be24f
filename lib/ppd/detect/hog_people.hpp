// Pedestrians by OpenCV's built-in HOG + linear SVM people detectors
// (Dalal-Triggs 64x128, Daimler 48x96), searched over scales. With a road
// (GroundConstraint) each scale is only searched in the band of rows where
// a person of that size can stand (paper section 5.3): most scales cover a
// thin strip, and people floating above the road or giants are never
// considered.
#pragma once

#include "ppd/detect/detection.hpp"
#include "ppd/detect/ground_constraint.hpp"

#include <opencv2/objdetect.hpp>

#include <vector>

namespace ppd::det {

enum class HogModel { DalalTriggs, Daimler };

struct HogParams {
  HogModel model = HogModel::DalalTriggs;
  double scale_step = 1.05;     // window growth between scales
  double hit_threshold = 0.0;   // SVM margin a window needs
  int stride = 8;               // window step, pixels of the scaled image
  float nms = 0.3f;             // boxes of one person overlap this much
  double max_scale = 8.0;       // largest window, in multiples of the model's
};

class HogPeopleDetector {
 public:
  explicit HogPeopleDetector(const HogParams& params = HogParams());

  // People in an 8-bit grey frame. `road`, when valid, confines the search.
  void detect(const cv::Mat& gray, const GroundConstraint* road, std::vector<Detection>& out);
  // Windows the last detect() evaluated (the cost the constraint saves).
  long long windowsEvaluated() const { return windows_; }
  const char* name() const;

 private:
  HogParams p_;
  cv::HOGDescriptor hog_;
  cv::Mat scaled_;
  std::vector<cv::Point> hits_;
  std::vector<double> weights_;
  long long windows_ = 0;
};

}  // namespace ppd::det
