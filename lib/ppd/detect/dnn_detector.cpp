#include "ppd/detect/dnn_detector.hpp"

#include "ppd/profile.hpp"

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

namespace ppd::det {

namespace {
// OpenCV's log quiet for a scope (a probe whose shape errors would only
// repeat the exception), restored however the scope ends.
class QuietOpenCvLog {
 public:
  QuietOpenCvLog() : level_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
  ~QuietOpenCvLog() { cv::utils::logging::setLogLevel(level_); }
  QuietOpenCvLog(const QuietOpenCvLog&) = delete;
  QuietOpenCvLog& operator=(const QuietOpenCvLog&) = delete;

 private:
  cv::utils::logging::LogLevel level_;
};
}  // namespace

const char* dnnFamilyName(DnnFamily f) {
  switch (f) {
    case DnnFamily::YoloDarknet: return "yolo-darknet";
    case DnnFamily::YoloFastestV2: return "yolo-fastestv2";
    case DnnFamily::Yolox: return "yolox";
    case DnnFamily::NanoDet: return "nanodet";
    case DnnFamily::Auto: break;
  }
  return "auto";
}

namespace {

bool endsWith(const std::string& s, const char* suffix) {
  const std::size_t n = std::char_traits<char>::length(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

// The [net] width and height of a darknet .cfg.
cv::Size darknetInputSize(const std::string& cfg) {
  std::ifstream in(cfg);
  int w = 0, h = 0;
  for (std::string line; std::getline(in, line);) {
    line.erase(std::remove_if(line.begin(), line.end(), ::isspace), line.end());
    if (line.rfind("width=", 0) == 0) w = std::atoi(line.c_str() + 6);
    if (line.rfind("height=", 0) == 0) h = std::atoi(line.c_str() + 7);
    if (w > 0 && h > 0) break;
  }
  return {w > 0 ? w : 320, h > 0 ? h : 320};
}

// A network output as rows x columns, whatever its leading unit dimensions.
cv::Mat rows(const cv::Mat& m) {
  const int cols = m.size[m.dims - 1];
  return m.reshape(1, int(m.total() / std::size_t(cols)));
}

inline float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

}  // namespace

DnnDetector::DnnDetector(const DnnParams& params) : p_(params), family_(params.family) {
  const std::string& m = p_.model;
  if (p_.input_size < 0 || p_.input_size % 32 != 0)
    throw std::runtime_error("input size " + std::to_string(p_.input_size) +
                             " is not a multiple of 32, the coarsest stride of the networks");
  if (!std::ifstream(m).good()) throw std::runtime_error("cannot read model \"" + m + "\"");
  try {
    if (endsWith(m, ".weights") || family_ == DnnFamily::YoloDarknet) {
      std::string cfg = p_.config.empty() ? m.substr(0, m.size() - 8) + ".cfg" : p_.config;
      if (!std::ifstream(cfg).good()) throw std::runtime_error("cannot read darknet config \"" + cfg + "\"");
      net_ = cv::dnn::readNetFromDarknet(cfg, m);
      family_ = DnnFamily::YoloDarknet;
      input_ = darknetInputSize(cfg);
    } else {
      net_ = cv::dnn::readNetFromONNX(m);
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error("\"" + m + "\" is not a model OpenCV can read: " + e.err);
  }
  if (net_.empty()) throw std::runtime_error("\"" + m + "\" holds no network");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  out_names_ = net_.getUnconnectedOutLayersNames();

  bool known = false;  // an ONNX family recognised by a pass at input_
  if (family_ != DnnFamily::YoloDarknet) {
    // Recognise the ONNX family by its outputs on a probe at each family's input size.
    const DnnFamily candidates[] = {DnnFamily::Yolox, DnnFamily::NanoDet, DnnFamily::YoloFastestV2};
    const cv::Size sizes[] = {{416, 416}, {320, 320}, {352, 352}};
    // A wrong input size makes OpenCV log shape errors before it throws: quiet while probing.
    {
      const QuietOpenCvLog quiet;
      for (int i = 0; i < 3 && !known; i++) {
        if (family_ != DnnFamily::Auto && family_ != candidates[i]) continue;
        try {
          input_ = sizes[i];
          const DnnFamily wanted = family_;
          family_ = candidates[i];
          forward(cv::Mat(input_, CV_8UC3, cv::Scalar::all(114)));
          const cv::Mat o = rows(outs_[0]);
          if (family_ == DnnFamily::Yolox) known = outs_.size() == 1 && o.cols == 85 && o.rows == 3549;
          if (family_ == DnnFamily::NanoDet) known = outs_.size() == 6;
          if (family_ == DnnFamily::YoloFastestV2) known = outs_.size() == 1 && o.cols == 95 && o.rows == 605;
          if (!known) family_ = wanted;
        } catch (const cv::Exception&) {
          family_ = params.family;  // this input size does not fit the network
        }
      }
    }
    if (!known) throw std::runtime_error("\"" + m + "\": outputs of no supported detector family (YOLOX, NanoDet, "
                                         "Yolo-FastestV2)");
  }
  // The family is known from its own size; only now another one.
  if (p_.input_size > 0 && cv::Size(p_.input_size, p_.input_size) != input_) {
    input_ = cv::Size(p_.input_size, p_.input_size);
    known = false;  // the probe's pass was at the other size
  }
  const std::string at = std::to_string(input_.width) + "x" + std::to_string(input_.height);
  // A graph with its own size in its reshapes (FastestV2, NanoDet) fails
  // at another: the exception says so, OpenCV's log of shapes would only repeat it.
  // (An ONNX model recognised at this size has run on it already.)
  if (!known) try {
      const QuietOpenCvLog quiet;
      forward(cv::Mat(input_, CV_8UC3, cv::Scalar::all(0)));
    } catch (const cv::Exception& e) {
      throw std::runtime_error("\"" + m + "\" fails on a test image at " + at + ": " + e.err);
    }
  // A graph whose reshapes hold its own grid can run at another size and
  // still give the old grid's rows: decoded, they would be boxes in the
  // wrong cells.
  if (!gridMatchesInput())
    throw std::runtime_error("\"" + m + "\" at " + at + " gives outputs of another grid than the input's");
}

bool DnnDetector::gridMatchesInput() const {
  // After a forward pass on an input-sized image (the YOLOX canvas is the input then).
  const auto cells = [this](int stride) { return (input_.width / stride) * (input_.height / stride); };
  switch (family_) {
    case DnnFamily::YoloFastestV2:
      return outs_.size() == 1 && rows(outs_[0]).rows == cells(16) + cells(32);
    case DnnFamily::Yolox:
      return outs_.size() == 1 && rows(outs_[0]).rows == cells(8) + cells(16) + cells(32);
    case DnnFamily::NanoDet:
      for (int stride : {8, 16, 32}) {
        int maps = 0;
        for (const cv::Mat& o : outs_) {
          const cv::Mat r = rows(o);
          maps += r.rows == cells(stride) && (r.cols == 80 || r.cols == 32);
        }
        if (maps != 2) return false;
      }
      return true;
    case DnnFamily::YoloDarknet:  // OpenCV's region layer takes its grid from its input
    case DnnFamily::Auto: break;
  }
  return true;
}

void DnnDetector::forward(const cv::Mat& bgr) {
  {
    StageTimer t(profile_, "dnn resize + blob");
    makeBlob(bgr);
  }
  StageTimer t(profile_, "dnn forward");
  net_.setInput(blob_);
  net_.forward(outs_, out_names_);
}

void DnnDetector::makeBlob(const cv::Mat& bgr) {
  switch (family_) {
    case DnnFamily::YoloDarknet:
      cv::dnn::blobFromImage(bgr, blob_, 1.0 / 255, input_, cv::Scalar(), true, false);
      break;
    case DnnFamily::YoloFastestV2:
      cv::dnn::blobFromImage(bgr, blob_, 1.0 / 255, input_, cv::Scalar(), false, false);
      break;
    case DnnFamily::Yolox: {
      // Letterbox: scaled to fit, top-left, the rest grey 114.
      letterbox_scale_ = std::min(float(input_.width) / bgr.cols, float(input_.height) / bgr.rows);
      // The canvas cut to the frame's aspect (whole cells of the coarsest
      // stride) rather than padded to the square: a 16:9 frame fills 416x256,
      // not 416x416, and the grey rows cost as much as the picture.
      canvas_ = input_;
      if (p_.fit_input) {
        const auto cells = [](float px) { return std::max(32, int(std::ceil(px / 32.0f)) * 32); };
        canvas_.width = std::min(input_.width, cells(bgr.cols * letterbox_scale_));
        canvas_.height = std::min(input_.height, cells(bgr.rows * letterbox_scale_));
      }
      letterbox_.create(canvas_, CV_8UC3);
      letterbox_.setTo(cv::Scalar::all(114));
      const cv::Size fit(std::max(1, int(std::lround(bgr.cols * letterbox_scale_))),
                         std::max(1, int(std::lround(bgr.rows * letterbox_scale_))));
      cv::resize(bgr, letterbox_(cv::Rect(cv::Point(), fit)), fit, 0, 0, cv::INTER_LINEAR);
      cv::dnn::blobFromImage(letterbox_, blob_, 1.0, canvas_, cv::Scalar(), false, false);
      break;
    }
    case DnnFamily::NanoDet: {
      cv::dnn::blobFromImage(bgr, blob_, 1.0, input_, cv::Scalar(103.53, 116.28, 123.675), false, false);
      // (x - mean) / std per channel.
      const float inv_std[3] = {1 / 57.375f, 1 / 57.12f, 1 / 58.395f};
      const std::size_t plane = std::size_t(input_.area());
      float* d = blob_.ptr<float>();
      for (int c = 0; c < 3; c++)
        for (std::size_t i = 0; i < plane; i++) d[std::size_t(c) * plane + i] *= inv_std[c];
      break;
    }
    case DnnFamily::Auto:
      throw std::logic_error("no detector family");
  }
}

void DnnDetector::add(std::vector<Detection>& out, const float* scores, int classes, float objectness, float x0,
                      float y0, float x1, float y1, cv::Size frame) const {
  int best = -1;
  float best_score = 0;
  for (int c = 0; c < classes; c++)
    if (scores[c] > best_score) {
      best_score = scores[c];
      best = c;
    }
  const float score = best_score * objectness;
  Detection d;
  if (best < 0 || score < p_.confidence || !roadUserOfCocoClass(best, d.object_class, d.vehicle_type)) return;
  x0 = std::clamp(x0, 0.0f, float(frame.width));
  x1 = std::clamp(x1, 0.0f, float(frame.width));
  y0 = std::clamp(y0, 0.0f, float(frame.height));
  y1 = std::clamp(y1, 0.0f, float(frame.height));
  if (x1 - x0 < 2 || y1 - y0 < 2) return;
  d.box = cv::Rect2f(x0, y0, x1 - x0, y1 - y0);
  d.score = score;
  out.push_back(d);
}

void DnnDetector::decodeDarknet(cv::Size f, std::vector<Detection>& out) const {
  // Rows of cx, cy, w, h (relative), objectness, class scores (OpenCV's
  // region layer has already multiplied them by the objectness).
  for (const cv::Mat& o : outs_) {
    const cv::Mat r = rows(o);
    for (int i = 0; i < r.rows; i++) {
      const float* p = r.ptr<float>(i);
      if (p[4] < p_.confidence) continue;
      const float cx = p[0] * f.width, cy = p[1] * f.height, w = p[2] * f.width, h = p[3] * f.height;
      add(out, p + 5, r.cols - 5, 1.0f, cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2, f);
    }
  }
}

void DnnDetector::decodeFastestV2(cv::Size f, std::vector<Detection>& out) const {
  // Cells of stride 16 (22x22 at the model's own 352) then of stride 32; per
  // cell 3 anchors' boxes, 3 objectness values, 80 class scores, all after a
  // sigmoid.
  static const float anchors[2][6] = {{12.64f, 19.39f, 37.88f, 51.48f, 55.71f, 138.31f},
                                      {126.91f, 78.23f, 131.57f, 214.55f, 279.92f, 258.87f}};
  const cv::Mat r = rows(outs_[0]);
  const float sx = float(f.width) / input_.width, sy = float(f.height) / input_.height;
  int row = 0;
  for (int level = 0; level < 2; level++) {
    const int stride = level == 0 ? 16 : 32, gw = input_.width / stride, gh = input_.height / stride;
    for (int i = 0; i < gh; i++)
      for (int j = 0; j < gw; j++, row++) {
        if (row >= r.rows) return;
        const float* p = r.ptr<float>(row);
        for (int a = 0; a < 3; a++) {
          const float obj = p[12 + a];
          if (obj < p_.confidence) continue;
          const float* b = p + 4 * a;
          const float cx = (b[0] * 2 - 0.5f + j) * stride, cy = (b[1] * 2 - 0.5f + i) * stride;
          const float w = (b[2] * 2) * (b[2] * 2) * anchors[level][2 * a];
          const float h = (b[3] * 2) * (b[3] * 2) * anchors[level][2 * a + 1];
          add(out, p + 15, 80, obj, (cx - w / 2) * sx, (cy - h / 2) * sy, (cx + w / 2) * sx, (cy + h / 2) * sy, f);
        }
      }
  }
}

void DnnDetector::decodeYolox(cv::Size f, std::vector<Detection>& out) const {
  // Rows over strides 8, 16, 32 (3549 for the 416x416 square): offsets in cells, log sizes, then
  // objectness and class scores (already through a sigmoid).
  const cv::Mat r = rows(outs_[0]);
  int row = 0;
  for (int stride : {8, 16, 32}) {
    const int gw = canvas_.width / stride, gh = canvas_.height / stride;
    for (int gy = 0; gy < gh; gy++)
      for (int gx = 0; gx < gw; gx++, row++) {
        if (row >= r.rows) return;
        const float* p = r.ptr<float>(row);
        if (p[4] < p_.confidence) continue;
        const float cx = (p[0] + gx) * stride, cy = (p[1] + gy) * stride;
        const float w = std::exp(p[2]) * stride, h = std::exp(p[3]) * stride;
        const float k = 1.0f / letterbox_scale_;
        add(out, p + 5, 80, p[4], (cx - w / 2) * k, (cy - h / 2) * k, (cx + w / 2) * k, (cy + h / 2) * k, f);
      }
  }
}

void DnnDetector::decodeNanoDet(cv::Size f, std::vector<Detection>& out) const {
  // Per stride 8, 16, 32 a class map [cells x 80] (sigmoid) and a box map
  // [cells x 32]: 4 sides x 8 bins, softmax, expected bin times the stride,
  // as distances from the cell centre. Output names do not match shapes:
  // pair by shape.
  const float sx = float(f.width) / input_.width, sy = float(f.height) / input_.height;
  for (int stride : {8, 16, 32}) {
    const int gw = input_.width / stride, gh = input_.height / stride, cells = gw * gh;
    cv::Mat cls, box;
    for (const cv::Mat& o : outs_) {
      const cv::Mat r = rows(o);
      if (r.rows != cells) continue;
      if (r.cols == 80) cls = r;
      if (r.cols == 32) box = r;
    }
    if (cls.empty() || box.empty()) continue;
    for (int c = 0; c < cells; c++) {
      const float* s = cls.ptr<float>(c);
      if (*std::max_element(s, s + 80) < p_.confidence) continue;
      const float* b = box.ptr<float>(c);
      float dist[4];
      for (int side = 0; side < 4; side++) {
        const float* bins = b + 8 * side;
        const float top = *std::max_element(bins, bins + 8);
        float sum = 0, expect = 0;
        for (int k = 0; k < 8; k++) {
          const float e = std::exp(bins[k] - top);
          sum += e;
          expect += e * float(k);
        }
        dist[side] = expect / sum * stride;
      }
      const float cx = (float(c % gw) + 0.5f) * stride, cy = (float(c / gw) + 0.5f) * stride;
      add(out, s, 80, 1.0f, (cx - dist[0]) * sx, (cy - dist[1]) * sy, (cx + dist[2]) * sx, (cy + dist[3]) * sy, f);
    }
  }
}

cv::Rect focusRegion(cv::Size frame, cv::Point2f centre, float zoom) {
  if (zoom <= 1 || centre.x < 0 || centre.y < 0 || frame.empty()) return {};
  const int w = int(std::lround(frame.width / zoom)), h = int(std::lround(frame.height / zoom));
  const int x = std::clamp(int(std::lround(centre.x - 0.5f * w)), 0, frame.width - w);
  const int y = std::clamp(int(std::lround(centre.y - 0.5f * h)), 0, frame.height - h);
  return {x, y, w, h};
}

void DnnDetector::detect(const cv::Mat& bgr, std::vector<Detection>& out, cv::Point2f focus_centre) {
  out.clear();
  if (bgr.empty()) return;
  CV_Assert(bgr.type() == CV_8UC3);
  const int w = bgr.cols, h = bgr.rows;
  if (w <= p_.max_aspect * h) {
    detectTile(bgr, out);
  } else {
    // Square-ish tiles (1.2 heights wide) overlapping by at least a fifth.
    const int tw = std::min(w, int(1.2f * h));
    const int n = int(std::ceil(double(w - tw) / (0.8 * tw))) + 1;
    for (int i = 0; i < n; i++) {
      const int x = n > 1 ? int(std::lround(double(w - tw) * i / (n - 1))) : 0;
      detectTile(bgr(cv::Rect(x, 0, tw, h)), tile_);
      for (Detection& d : tile_) {
        d.box.x += float(x);
        out.push_back(d);
      }
    }
  }
  const cv::Rect focus = focusRegion(bgr.size(), focus_centre, p_.zoom);
  if (!focus.empty()) {
    detectTile(bgr(focus), tile_);
    const std::size_t whole = out.size();
    const float edge = 2;
    for (Detection& d : tile_) {
      // A box cut by the region's edge is part of something bigger, which the
      // whole-frame pass sees; the frame's own edges cut nothing further.
      const bool cut = (d.box.x < edge && focus.x > 0) || (d.box.y < edge && focus.y > 0) ||
                       (d.box.x + d.box.width > focus.width - edge && focus.x + focus.width < bgr.cols) ||
                       (d.box.y + d.box.height > focus.height - edge && focus.y + focus.height < bgr.rows);
      if (cut) continue;
      d.box.x += float(focus.x);
      d.box.y += float(focus.y);
      // Magnified, the parts of a near road user (a window, a wheel, a
      // reflection in its rear) look like small ones of its kind: a box mostly
      // inside a much bigger one of the same class that the whole frame saw is
      // one of those parts.
      bool part = false;
      for (std::size_t i = 0; i < whole && !part; i++) {
        const Detection& big = out[i];
        part = big.object_class == d.object_class && big.box.area() > 2 * d.box.area() &&
               (big.box & d.box).area() > 0.7f * d.box.area();
      }
      if (!part) out.push_back(d);
    }
  }
  StageTimer t(profile_, "dnn nms");
  suppressOverlaps(out, p_.nms);
}

void DnnDetector::detectTile(const cv::Mat& bgr, std::vector<Detection>& out) {
  out.clear();
  forward(bgr);
  StageTimer t(profile_, "dnn decode");
  switch (family_) {
    case DnnFamily::YoloDarknet: decodeDarknet(bgr.size(), out); break;
    case DnnFamily::YoloFastestV2: decodeFastestV2(bgr.size(), out); break;
    case DnnFamily::Yolox: decodeYolox(bgr.size(), out); break;
    case DnnFamily::NanoDet: decodeNanoDet(bgr.size(), out); break;
    case DnnFamily::Auto: break;
  }
}

}  // namespace ppd::det
