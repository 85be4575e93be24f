// Road users from a small pretrained COCO detector run by OpenCV's dnn module:
// Yolo-Fastest (darknet .cfg + .weights), Yolo-FastestV2, YOLOX and NanoDet
// (ONNX). Each family has its own input convention and output decoding; the
// family is recognised from the file and the network's output shapes.
#pragma once

#include "ppd/profile.hpp"

#include "ppd/detect/detection.hpp"

#include <opencv2/dnn.hpp>

#include <string>
#include <vector>

namespace ppd::det {

enum class DnnFamily { Auto, YoloDarknet, YoloFastestV2, Yolox, NanoDet };
const char* dnnFamilyName(DnnFamily f);

struct DnnParams {
  std::string model;   // .weights (with `config`) or .onnx
  std::string config;  // darknet .cfg; empty: the model's name with .cfg
  DnnFamily family = DnnFamily::Auto;
  float confidence = 0.3f;  // minimum score kept
  float nms = 0.45f;        // IoU above which the weaker of two boxes goes
  // Frames wider than this many heights run as overlapping tiles: the
  // networks take squares, and squeezing a 3.3:1 KITTI frame into one
  // shrinks a car 30 m ahead to a few pixels wide.
  float max_aspect = 1.8f;
  // Magnification of the second pass over the focus region (see detect());
  // 1 or less: no second pass.
  float zoom = 2.5f;
  // YOLOX: feed the network a canvas of the image's aspect (rounded up to
  // 32 px) instead of the square it was trained on, padded; the same
  // scale, 38 % fewer pixels for a 16:9 frame. false: the square.
  bool fit_input = true;
  // The side of the square the network runs at, a multiple of 32 (the
  // coarsest stride); 0: the model's own (320 for Yolo-Fastest's .cfg and
  // NanoDet, 352 for FastestV2, 416 for YOLOX). Smaller is cheaper and
  // misses more of the small far objects. A model whose graph is fixed to
  // its own size is refused with the reason.
  int input_size = 0;
};

// The region of a `frame`-sized image that DnnDetector::detect() searches
// again at `zoom` times the magnification: 1/zoom of the frame each way,
// centred on `centre` as far as the frame allows. Empty when zoom <= 1 or
// the centre is negative (no focus).
cv::Rect focusRegion(cv::Size frame, cv::Point2f centre, float zoom);

class DnnDetector {
 public:
  // Loads and checks the model (one forward pass on a blank image). Throws
  // std::runtime_error saying what is wrong with the file.
  explicit DnnDetector(const DnnParams& params);

  // Road users in a BGR frame (CV_8UC3), boxes in its pixels. `focus`, when
  // not empty, is searched a second time on its own at `zoom` times the
  // magnification: far road users, a few pixels tall in the network's input,
  // are all near the horizon. Its size is the frame's over zoom.
  void detect(const cv::Mat& bgr, std::vector<Detection>& out, cv::Point2f focus_centre = {-1, -1});
  DnnFamily family() const { return family_; }
  cv::Size inputSize() const { return input_; }
  // Each stage's CPU time goes to `profile` from now on (null: none).
  void setProfile(StageProfile* profile) { profile_ = profile; }

 private:
  void forward(const cv::Mat& bgr);
  bool gridMatchesInput() const;
  void makeBlob(const cv::Mat& bgr);
  void detectTile(const cv::Mat& bgr, std::vector<Detection>& out);
  void decodeDarknet(cv::Size frame, std::vector<Detection>& out) const;
  void decodeFastestV2(cv::Size frame, std::vector<Detection>& out) const;
  void decodeYolox(cv::Size frame, std::vector<Detection>& out) const;
  void decodeNanoDet(cv::Size frame, std::vector<Detection>& out) const;
  void add(std::vector<Detection>& out, const float* class_scores, int classes, float objectness, float x0,
           float y0, float x1, float y1, cv::Size frame) const;

  DnnParams p_;
  DnnFamily family_ = DnnFamily::Auto;
  cv::dnn::Net net_;
  cv::Size input_;
  std::vector<std::string> out_names_;
  std::vector<cv::Mat> outs_;
  cv::Mat blob_, letterbox_;
  std::vector<Detection> tile_;
  float letterbox_scale_ = 1;  // YOLOX: input pixels per frame pixel
  cv::Size canvas_;             // YOLOX: the blob's size (fit_input)
  StageProfile* profile_ = nullptr;
};

}  // namespace ppd::det
