// HOG + linear SVM sliding-window detectors: OpenCV's built-in people models
// (Dalal-Triggs 64x128, Daimler 48x96) and the vehicle-rear model this project
// trains (ppd-train-detector), searched over scales. With a road
// (GroundConstraint) each scale is searched only in the band of rows where an
// object of that size can stand (paper section 5.3): most scales cover a thin
// strip, and people floating above the road or giants are never considered.
#pragma once

#include "ppd/detect/detection.hpp"
#include "ppd/detect/ground_constraint.hpp"
#include "ppd/detect/hog_features.hpp"

#include <opencv2/objdetect.hpp>

#include <string>
#include <vector>

namespace ppd::det {

// A trained window: its HOG layout, SVM weights (bias last) and where the
// object lies inside it.
struct HogWindowModel {
  std::string name;
  ObjectClass object_class = ObjectClass::Pedestrian;
  VehicleType vehicle_type = VehicleType::None;
  cv::Size window{64, 128};
  cv::Size block{16, 16}, block_stride{8, 8}, cell{8, 8};
  int bins = 9;
  std::vector<float> weights;
  cv::Rect2f object{0.25f, 0.125f, 0.5f, 0.75f};  // fractions of the window
  double threshold = 0;  // SVM margin a window needs
  // A second, richer linear SVM that every window passing the first must
  // pass too (colour models: HOG of each YCrCb channel, colour histograms and
  // a 16x16 thumbnail of the window resized to 64x64); empty: none.
  std::vector<float> verifier;
  // The verifier for frames without colour (a grey camera: KITTI's image_0):
  // HOG of the grey window, its 32-bin histogram and a 16x16 thumbnail
  // (greyVerifierFeatures). Trained on the same crops made grey. The colour
  // verifier fed a grey frame sees flat chroma, which no training crop had,
  // and passes whatever the first stage passes (held-out non-vehicles: 30 %
  // and 9 % made grey against 0 % and 0.5 % in colour). Empty: grey frames
  // go to the colour verifier.
  std::vector<float> verifier_grey;

  static HogWindowModel dalalTriggs();
  static HogWindowModel daimler();
  // OpenCV YAML written by save(); throws std::runtime_error with the reason.
  static HogWindowModel load(const std::string& path);
  void save(const std::string& path, const std::string& comment = "") const;
  cv::HOGDescriptor descriptor() const;
};

struct HogSearch {
  // Window growth between scales. 1.15, not Dalal and Triggs' 1.05: on
  // rendered drives coarser steps scored higher (the verifiers settle the
  // fit) at half the cost; 1.2 misses the KITTI pedestrian.
  double scale_step = 1.15;
  int stride = 8;            // window step, pixels of the scaled image
  float nms = 0.3f;          // boxes of one object overlap this much
  double max_scale = 8.0;    // largest window, in multiples of the model's
  // Smallest object searched, pixels tall; below the model's own object
  // height the frame is upsampled (costly: each halving of it costs about
  // two full-resolution scales). 0: the model's own height.
  double min_object_height = 0;
  // cv::HOGDescriptor::detect on every scale, as plain OpenCV HOG does (the
  // benchmark's baseline); false: the project's own features (hog_features.hpp),
  // the same margins computed once per block, when the layout allows.
  bool opencv_features = false;
};

// What computing the verifier's features needs, kept between calls so that
// verifying a window allocates nothing.
struct VerifierScratch {
  cv::Mat resized, ycrcb, channel, thumbnail;
  HogBlockGrid grid;
};

// The block grids of one frame's scaled strips, kept for the frame so that
// a second detector searching the same scales of the same image (the people
// and vehicle first stages share the scale ladder and the 8-pixel block
// layout) reads the blocks instead of computing them again.
class HogFrameGrids {
 public:
  struct Level {
    double scale = 0;
    int top = 0, bottom = 0;  // the frame rows it covers
    HogBlockGrid grid;
  };
  // A new frame: forget the levels (their memory is kept).
  void reset() { used_ = 0; image_ = nullptr; }
  // The level of `image` at `scale` whose rows include [top, bottom), if any.
  const Level* find(const cv::Mat& image, double scale, int top, int bottom) const;
  // A level to fill for `image`; discards the levels of any other image.
  Level& add(const cv::Mat& image);

 private:
  std::vector<Level> levels_;
  std::size_t used_ = 0;
  const uchar* image_ = nullptr;
  cv::Size image_size_;
};

class HogDetector {
 public:
  HogDetector(const HogWindowModel& model, const HogSearch& search = HogSearch());

  // Objects in an 8-bit frame (grey or BGR; a model trained on colour HOG
  // still scores grey gradients, a little differently). `road`, when valid,
  // confines the search. Appends to `out`.
  // `verifier_image`, when not empty, is the colour frame the verifier
  // looks at while the first stage searches `image` (the grey frame).
  void detect(const cv::Mat& image, const GroundConstraint* road, std::vector<Detection>& out,
              const cv::Mat& verifier_image = cv::Mat());
  // Windows the last detect() evaluated (the cost the constraint saves).
  long long windowsEvaluated() const { return windows_; }
  // First-stage windows the last detect() passed to the verifier.
  int windowsVerified() const { return verified_; }
  const HogWindowModel& model() const { return model_; }
  // Grids to record this detector's levels in and to take levels from (not
  // owned; nullptr: none). Whoever shares them resets them every frame.
  void shareGrids(HogFrameGrids* grids) { shared_ = grids; }

 private:
  HogWindowModel model_;
  HogSearch s_;
  cv::HOGDescriptor hog_;
  cv::Mat scaled_;
  std::vector<cv::Point> hits_;
  std::vector<double> weights_;
  std::vector<Detection> found_;
  // `grey`: the frame has no colour, the grey verifier decides (when the
  // model has one).
  void verify(const cv::Mat& image, bool grey);
  void searchScaled();  // windows of scaled_ into hits_ and weights_ (OpenCV's HOG)
  // Windows of `grid` whose top block row is in [first_row, end_row) into hits_ and weights_.
  void searchGrid(const HogBlockGrid& grid, int first_row, int end_row);
  HogFrameGrids* shared_ = nullptr;
  std::vector<cv::Rect2f> windows_of_found_, rejected_;
  std::vector<int> order_, accepted_;
  VerifierScratch verifier_scratch_;
  // The frame halved again and again (area means), built as the verifier
  // first needs each level: a large window is cut from the smallest level
  // where it is still at least 64 px, so shrinking it to 64x64 reads a few
  // thousand pixels, not all of its own. halves_[k] is the frame / 2^(k+1).
  std::vector<cv::Mat> halves_;
  int halves_built_ = 0;
  const cv::Mat& half(const cv::Mat& image, int level);
  // The project's own HOG (hog_features.hpp) when the model's layout and the
  // stride allow it, else OpenCV's.
  bool own_hog_ = false;
  HogBlockGrid grid_;
  HogGridScratch grid_scratch_;  // for the grids it records in shared_
  HogWindowScorer scorer_;
  std::vector<float> features_;
  long long windows_ = 0;
  int verified_ = 0;
};

// Linear SVM weights (bias last) separating rows of `positives` from rows
// of `negatives` (CV_32F, one sample a row), positive for the first. `C` is
// the SVM's cost.
std::vector<float> trainLinearSvm(const cv::Mat& positives, const cv::Mat& negatives, double C);
// w . x + b.
double linearMargin(const std::vector<float>& weights, const std::vector<float>& x);

// The verifier's features of a BGR crop (any size; resized to 64x64): the
// HOG of the 64x64 window (cv::HOGDescriptor's layout of verifierDescriptor())
// and a 32-bin histogram of each YCrCb channel, then a 16x16 thumbnail.
void verifierFeatures(const cv::Mat& bgr, std::vector<float>& out, VerifierScratch& scratch);
// The grey verifier's features of a crop (grey or BGR, made grey; any size,
// resized to 64x64): the same HOG, 32-bin histogram and 16x16 thumbnail of
// the one channel.
void greyVerifierFeatures(const cv::Mat& crop, std::vector<float>& out, VerifierScratch& scratch);
cv::HOGDescriptor verifierDescriptor();
// Whether an 8-bit frame holds colour: a one-channel image does not, nor a
// BGR one whose channels agree (within 4 levels) on all but 1 % of a grid
// of samples every 8 pixels; a grey camera's frames through I420 are
// exactly equal, a colour camera's differ on most of the picture.
bool hasColour(const cv::Mat& image);

// The first-stage margin of a crop of the model's window size (positive: object).
double windowMargin(const HogWindowModel& m, const cv::HOGDescriptor& hog, const cv::Mat& crop,
                    std::vector<float>& scratch);
// Whether a crop of the window size is an object: both stages. `grey`: the
// crop is from a frame without colour (the grey verifier, if the model has
// one, decides).
bool classifyCrop(const HogWindowModel& m, const cv::HOGDescriptor& hog, const cv::Mat& crop,
                  std::vector<float>& scratch, VerifierScratch& verifier_scratch, bool grey = false);

}  // namespace ppd::det
