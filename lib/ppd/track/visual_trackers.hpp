// Visual trackers that find an object again from its appearance when the
// detector missed it (paper section 6), usable on their own too:
//
// - PartitionHistogramTracker (pedestrians; the paper's P-ML, its ref. 23):
//   the box split 2x1 (upper and lower half), a colour histogram of each
//   part and one of the surrounding background; every pixel's probability
//   of being object under part j, D_j(u) = h_j(c(u)) / (h_j(c(u)) + h_bg(c(u))),
//   from the histograms (back-projection). The object is where the window
//   maximises equation 5,
//       L(u) = 1/M Σ_i K(u_i - u) D_g(u_i)(u_i),
//   K an Epanechnikov kernel over the window, g(u_i) the part a pixel of the
//   window falls in, normalised here by Σ K rather than M so that L is a mean
//   probability in [0, 1]. Searched exhaustively near the prediction, coarse
//   then fine: the window that holds the most object pixels, not the peak of
//   the density that mean-shift climbs to. Scale: of the window and windows
//   5 % smaller and larger at the best place, the one whose L most exceeds
//   the mean density in a ring around it (our addition; equation 5 alone
//   prefers small windows).
// - HsvTemplateTracker (vehicles; the paper's TM): the box's pixels as an
//   HSV template; the object is the window of least mean colour difference
//   to it (squared distance in the HSV cone (S cos H, S sin H, V), which
//   needs no hue wrap and ignores the hue of grey pixels), over positions
//   near the prediction (every other one, then the best one's neighbours)
//   and three scales (the other two next to the best place).
// - MeanShiftTracker, the baseline (Comaniciu et al. 2003 as OpenCV has
//   it): a hue histogram back-projected, cv::meanShift from the prediction,
//   window of fixed size.
//
// Colours: the hue-saturation histograms have 16 x 8 bins for pixels with
// enough saturation and value and 4 value bins for the grey rest.
//
// Work scale: a box is searched at `work_height` pixels high whatever its
// size in the frame (regions are resized before the colour conversion), so
// the cost per track is nearly constant. Callers give the trackers BGR
// regions of the frame, not frames: region() says which, so that a caller
// converting from YUV converts only those pixels.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <vector>

namespace ppd::track {

enum class VisualTrackerKind { PartitionHistogram, HsvTemplate, MeanShift };

struct VisualTrackerParams {
  double search = 0.4;       // search radius around the prediction, in box widths and heights
  int work_height = 32;      // px: the height a box is searched at
  bool adapt_scale = true;   // search 5 % smaller and larger boxes too (not MeanShift)
  double scale_step = 0.05;
  // A result is accepted when its confidence (1: as good as the model on
  // its own frame) is at least this.
  double min_confidence = 0.6;
  // HsvTemplate: mean squared cone distance that gives confidence 0.5 (cone
  // coordinates in [0, 1]).
  double template_half_difference = 0.04;
};

class VisualTracker {
 public:
  explicit VisualTracker(const VisualTrackerParams& p) : p_(p) {}
  virtual ~VisualTracker() = default;
  VisualTracker(const VisualTracker&) = delete;
  VisualTracker& operator=(const VisualTracker&) = delete;

  // The frame region init() and track() read around `box`, within `frame`;
  // empty when the box is outside it.
  cv::Rect region(const cv::Rect2f& box, cv::Size frame) const;
  // Builds the object model from `box` (frame pixels). `bgr` is the frame
  // region `origin` + its size (region(box), or the whole frame with origin
  // 0). False (and no model) for a box that is empty or mostly outside.
  bool init(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& box);
  // Searches near `predicted` (bgr: the frame region of region(predicted)).
  // True with the box found when its confidence passes min_confidence.
  bool track(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& predicted, cv::Rect2f& found,
             double& confidence);
  bool ready() const { return ready_; }
  virtual VisualTrackerKind kind() const = 0;
  const VisualTrackerParams& params() const { return p_; }

 protected:
  // At work scale: `hsv` is the region resized by `scale` (work px per frame
  // px), `box` the box in its pixels.
  virtual bool build(const cv::Mat& hsv, const cv::Rect2d& box) = 0;
  virtual bool search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found, double& confidence) = 0;
  VisualTrackerParams p_;

 private:
  // The region around `box` as HSV at work scale, the box in its pixels and
  // the horizontal scale (work px per frame px).
  bool workImage(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& box, cv::Mat& hsv, cv::Rect2d& work_box,
                 double& scale);
  bool ready_ = false;
  cv::Point2d work_origin_;  // frame pixel of the work image's top left
  double work_scale_y_ = 1;  // work px per frame px, vertically
  cv::Mat resized_, hsv_;    // reused
};

class PartitionHistogramTracker : public VisualTracker {
 public:
  explicit PartitionHistogramTracker(const VisualTrackerParams& p = VisualTrackerParams()) : VisualTracker(p) {}
  VisualTrackerKind kind() const override { return VisualTrackerKind::PartitionHistogram; }
  // Equation 5 for the window `box` (work pixels) of the last search's
  // density images; for tests.
  double likelihood(const cv::Rect& box) const;

 protected:
  bool build(const cv::Mat& hsv, const cv::Rect2d& box) override;
  bool search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found, double& confidence) override;

 private:
  void densities(const cv::Mat& hsv);
  void makeKernel(int w, int h);
  double ringMean(const cv::Rect& box) const;
  std::vector<float> part_[2];  // D_j per colour bin
  double model_likelihood_ = 0;
  cv::Mat bins_, density_[2], either_, integral_;  // reused
  cv::Mat kernel_;
  double kernel_sum_ = 0;
};

class HsvTemplateTracker : public VisualTracker {
 public:
  explicit HsvTemplateTracker(const VisualTrackerParams& p = VisualTrackerParams()) : VisualTracker(p) {}
  VisualTrackerKind kind() const override { return VisualTrackerKind::HsvTemplate; }

 protected:
  bool build(const cv::Mat& hsv, const cv::Rect2d& box) override;
  bool search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found, double& confidence) override;

 private:
  // Squared distance of `templ` to the window at (x, y); stops once past `bound`.
  double difference(const cv::Mat& templ, int x, int y, double bound) const;
  cv::Mat template_;       // cone coordinates, CV_32FC3
  cv::Mat cone_, scaled_;  // reused
};

class MeanShiftTracker : public VisualTracker {
 public:
  explicit MeanShiftTracker(const VisualTrackerParams& p = VisualTrackerParams()) : VisualTracker(p) {}
  VisualTrackerKind kind() const override { return VisualTrackerKind::MeanShift; }

 protected:
  bool build(const cv::Mat& hsv, const cv::Rect2d& box) override;
  bool search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found, double& confidence) override;

 private:
  cv::Mat histogram_, back_;
  double model_density_ = 0;
};

std::unique_ptr<VisualTracker> makeVisualTracker(VisualTrackerKind kind,
                                                 const VisualTrackerParams& p = VisualTrackerParams());

// The colour bin of an HSV pixel (OpenCV's 8-bit ranges): 16 x 8
// hue-saturation bins, then 4 value bins for pixels of low saturation or value.
int colourBin(const cv::Vec3b& hsv);
inline constexpr int kColourBins = 16 * 8 + 4;

}  // namespace ppd::track
