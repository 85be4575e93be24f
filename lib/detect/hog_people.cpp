#include "ppd/detect/hog_people.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::det {

namespace {

// Where the person is inside a detection window (both models train on
// people filling about three quarters of the window's height and half its width).
constexpr double kPersonTop = 0.125, kPersonHeight = 0.75, kPersonLeft = 0.25, kPersonWidth = 0.5;

}  // namespace

HogPeopleDetector::HogPeopleDetector(const HogParams& p)
    : p_(p),
      hog_(p.model == HogModel::Daimler ? cv::Size(48, 96) : cv::Size(64, 128), cv::Size(16, 16), cv::Size(8, 8),
           cv::Size(8, 8), 9) {
  hog_.setSVMDetector(p_.model == HogModel::Daimler ? cv::HOGDescriptor::getDaimlerPeopleDetector()
                                                    : cv::HOGDescriptor::getDefaultPeopleDetector());
}

const char* HogPeopleDetector::name() const {
  return p_.model == HogModel::Daimler ? "hog-daimler" : "hog-dalal-triggs";
}

void HogPeopleDetector::detect(const cv::Mat& gray, const GroundConstraint* road, std::vector<Detection>& out) {
  out.clear();
  windows_ = 0;
  if (gray.empty()) return;
  CV_Assert(gray.type() == CV_8UC1);
  const cv::Size win = hog_.winSize;
  const bool constrained = road && road->valid();
  const HeightRange people = typicalHeight(ObjectClass::Pedestrian);
  for (double s = 1.0; s <= p_.max_scale; s *= p_.scale_step) {
    const double win_w = win.width * s, win_h = win.height * s;
    if (win_w > gray.cols || win_h > gray.rows) break;
    // The rows this scale looks at.
    int top = 0, bottom = gray.rows;
    if (constrained) {
      const auto feet = road->bottomRows(kPersonHeight * win_h, people);
      if (!feet) continue;
      top = std::max(0, int(std::floor(feet->first - (kPersonTop + kPersonHeight) * win_h)));
      bottom = std::min(gray.rows, int(std::ceil(feet->second + kPersonTop * win_h)) + 1);
      if (bottom - top < win_h) continue;
    }
    const cv::Mat strip = gray.rowRange(top, bottom);
    const cv::Size size(int(std::lround(strip.cols / s)), int(std::lround(strip.rows / s)));
    if (size.width < win.width || size.height < win.height) continue;
    cv::resize(strip, scaled_, size, 0, 0, cv::INTER_LINEAR);
    hog_.detect(scaled_, hits_, weights_, p_.hit_threshold, cv::Size(p_.stride, p_.stride));
    windows_ += (long long)((size.width - win.width) / p_.stride + 1) * ((size.height - win.height) / p_.stride + 1);
    for (std::size_t i = 0; i < hits_.size(); i++) {
      Detection d;
      d.object_class = ObjectClass::Pedestrian;
      d.box = cv::Rect2f(float((hits_[i].x + kPersonLeft * win.width) * s),
                         float(top + (hits_[i].y + kPersonTop * win.height) * s), float(kPersonWidth * win_w),
                         float(kPersonHeight * win_h));
      // SVM margin to 0..1: 0.5 at the decision boundary.
      d.score = float(1.0 / (1.0 + std::exp(-2.0 * weights_[i])));
      if (constrained && !road->plausible(d.box, d.object_class)) continue;
      out.push_back(d);
    }
  }
  suppressOverlaps(out, p_.nms);
}

}  // namespace ppd::det
