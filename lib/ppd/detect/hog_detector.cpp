#include "ppd/detect/hog_detector.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace ppd::det {

namespace {
constexpr int kVerifierSide = 64;  // the verifier's window, pixels square
}  // namespace

HogWindowModel HogWindowModel::dalalTriggs() {
  HogWindowModel m;
  m.name = "hog-dalal-triggs";
  m.window = {64, 128};
  m.weights = cv::HOGDescriptor::getDefaultPeopleDetector();
  return m;
}

HogWindowModel HogWindowModel::daimler() {
  HogWindowModel m;
  m.name = "hog-daimler";
  m.window = {48, 96};
  m.weights = cv::HOGDescriptor::getDaimlerPeopleDetector();
  // Its margins are wider than Dalal-Triggs': at 0 it fires on most textures.
  m.threshold = 1.0;
  return m;
}

cv::HOGDescriptor HogWindowModel::descriptor() const {
  return cv::HOGDescriptor(window, block, block_stride, cell, bins);
}

HogWindowModel HogWindowModel::load(const std::string& path) {
  HogWindowModel m;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) throw std::runtime_error("cannot read HOG model \"" + path + "\"");
    std::string cls;
    fs["name"] >> m.name;
    fs["class"] >> cls;
    m.object_class = cls == "vehicle" ? ObjectClass::Vehicle : cls == "cyclist" ? ObjectClass::Cyclist
                                                                                  : ObjectClass::Pedestrian;
    if (cls == "vehicle") m.vehicle_type = VehicleType::Car;
    fs["window"] >> m.window;
    fs["block"] >> m.block;
    fs["block_stride"] >> m.block_stride;
    fs["cell"] >> m.cell;
    fs["bins"] >> m.bins;
    fs["object"] >> m.object;
    fs["threshold"] >> m.threshold;
    fs["weights"] >> m.weights;
    fs["verifier"] >> m.verifier;
    fs["verifier_grey"] >> m.verifier_grey;
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a readable HOG model (" + e.msg + ")");
  }
  const std::size_t expected = m.descriptor().getDescriptorSize() + 1;
  if (m.window.area() <= 0 || m.weights.size() != expected)
    throw std::runtime_error(path + ": " + std::to_string(m.weights.size()) + " weights, the layout needs " +
                             std::to_string(expected));
  if (!m.verifier.empty()) {
    std::vector<float> f;
    VerifierScratch scratch;
    verifierFeatures(cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(0)), f, scratch);
    if (m.verifier.size() != f.size() + 1)
      throw std::runtime_error(path + ": the verifier has " + std::to_string(m.verifier.size()) + " weights, not " +
                               std::to_string(f.size() + 1));
  }
  if (!m.verifier_grey.empty()) {
    std::vector<float> f;
    VerifierScratch scratch;
    greyVerifierFeatures(cv::Mat(64, 64, CV_8UC1, cv::Scalar::all(0)), f, scratch);
    if (m.verifier_grey.size() != f.size() + 1)
      throw std::runtime_error(path + ": the grey verifier has " + std::to_string(m.verifier_grey.size()) +
                               " weights, not " + std::to_string(f.size() + 1));
  }
  return m;
}

void HogWindowModel::save(const std::string& path, const std::string& comment) const {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
  if (!comment.empty()) fs.writeComment(comment);
  fs << "name" << name;
  fs << "class" << (object_class == ObjectClass::Vehicle ? "vehicle" : object_class == ObjectClass::Cyclist
                                                                          ? "cyclist"
                                                                          : "pedestrian");
  fs << "window" << window << "block" << block << "block_stride" << block_stride << "cell" << cell;
  fs << "bins" << bins << "object" << object << "threshold" << threshold;
  fs << "weights" << weights;
  if (!verifier.empty()) fs << "verifier" << verifier;
  if (!verifier_grey.empty()) fs << "verifier_grey" << verifier_grey;
}

HogDetector::HogDetector(const HogWindowModel& model, const HogSearch& search)
    : model_(model), s_(search), hog_(model.descriptor()) {
  hog_.setSVMDetector(model_.weights);
  own_hog_ = !s_.opencv_features && HogBlockGrid::supports(model_.block, model_.block_stride, model_.cell, model_.bins) &&
             s_.stride % HogBlockGrid::kStride == 0 && model_.window.width % HogBlockGrid::kStride == 0 &&
             model_.window.height % HogBlockGrid::kStride == 0;
  if (own_hog_) scorer_ = HogWindowScorer(model_.weights, model_.window);
}

void HogDetector::searchScaled() { hog_.detect(scaled_, hits_, weights_, model_.threshold, cv::Size(s_.stride, s_.stride)); }

void HogDetector::searchGrid(const HogBlockGrid& grid, int first_row, int end_row) {
  // The same windows and margins as cv::HOGDescriptor::detect, each block computed once.
  hits_.clear();
  weights_.clear();
  const int step = s_.stride / HogBlockGrid::kStride;
  end_row = std::min(end_row, grid.rows() - scorer_.rows() + 1);
  for (int by = first_row; by < end_row; by += step)
    for (int bx = 0; bx + scorer_.cols() <= grid.cols(); bx += step) {
      const float margin = scorer_.margin(grid, bx, by);
      if (margin >= model_.threshold) {
        hits_.emplace_back(bx * HogBlockGrid::kStride, by * HogBlockGrid::kStride);
        weights_.push_back(margin);
      }
    }
}

const HogFrameGrids::Level* HogFrameGrids::find(const cv::Mat& image, double scale, int top, int bottom) const {
  if (image.data != image_ || image.size() != image_size_) return nullptr;
  for (std::size_t i = 0; i < used_; i++) {
    const Level& l = levels_[i];
    if (l.scale == scale && l.top <= top && l.bottom >= bottom) return &l;
  }
  return nullptr;
}

HogFrameGrids::Level& HogFrameGrids::add(const cv::Mat& image) {
  if (image.data != image_ || image.size() != image_size_) {
    used_ = 0;
    image_ = image.data;
    image_size_ = image.size();
  }
  if (used_ == levels_.size()) levels_.emplace_back();
  return levels_[used_++];
}

void HogDetector::detect(const cv::Mat& image, const GroundConstraint* road, std::vector<Detection>& out,
                         const cv::Mat& verifier_image) {
  windows_ = 0;
  verified_ = 0;
  if (image.empty()) return;
  CV_Assert(image.depth() == CV_8U);
  found_.clear();
  windows_of_found_.clear();
  const cv::Size win = model_.window;
  const cv::Rect2f& obj = model_.object;
  const bool constrained = road && road->valid();
  const HeightRange range = typicalHeight(model_.object_class);
  const double model_height = obj.height * win.height;
  const double first = s_.min_object_height > 0 ? std::min(1.0, s_.min_object_height / model_height) : 1.0;
  for (double s = first; s <= s_.max_scale; s *= s_.scale_step) {
    const double win_w = win.width * s, win_h = win.height * s;
    if (win_w > image.cols || win_h > image.rows) break;
    // The rows this scale looks at: where the object's bottom can be.
    int top = 0, bottom = image.rows;
    if (constrained) {
      const auto rows = road->bottomRows(obj.height * win_h, range);
      if (!rows) continue;
      top = std::max(0, int(std::floor(rows->first - (obj.y + obj.height) * win_h)));
      bottom = std::min(image.rows, int(std::ceil(rows->second + (1 - obj.y - obj.height) * win_h)) + 1);
      if (bottom - top < win_h) continue;
    }
    // Another detector's grid of this scale covering these rows, if shared;
    // windows start on its block rows from the first that reaches ours. (A
    // block row of slack either side, for its other 8-pixel phase, only
    // added false vehicles on the rendered drives: AP 0.288 -> 0.281.)
    const HogFrameGrids::Level* level = own_hog_ && shared_ ? shared_->find(image, s, top, bottom) : nullptr;
    if (level) {
      const double offset = (top - level->top) / s;  // our first row in its scaled strip
      const int first_row = std::max(0, int(std::floor(offset / HogBlockGrid::kStride)));
      const int end_row = int(std::floor(((bottom - level->top) / s - win.height) / HogBlockGrid::kStride)) + 1;
      searchGrid(level->grid, first_row, end_row);
      windows_ += (long long)std::max(0, std::min(end_row, level->grid.rows() - scorer_.rows() + 1) - first_row) *
                  ((level->grid.cols() - scorer_.cols()) / (s_.stride / HogBlockGrid::kStride) + 1);
      top = level->top;
    } else {
      const cv::Mat strip = image.rowRange(top, bottom);
      const cv::Size size(int(std::lround(strip.cols / s)), int(std::lround(strip.rows / s)));
      if (size.width < win.width || size.height < win.height) continue;
      cv::resize(strip, scaled_, size, 0, 0, cv::INTER_LINEAR);
      if (own_hog_) {
        HogFrameGrids::Level* mine = nullptr;
        if (shared_) {
          mine = &shared_->add(image);
          mine->scale = s;
          mine->top = top;
          mine->bottom = bottom;
        }
        HogBlockGrid& grid = mine ? mine->grid : grid_;
        grid.compute(scaled_, grid_scratch_);
        searchGrid(grid, 0, grid.rows());
      } else {
        searchScaled();
      }
      windows_ += (long long)((size.width - win.width) / s_.stride + 1) * ((size.height - win.height) / s_.stride + 1);
    }
    for (std::size_t i = 0; i < hits_.size(); i++) {
      Detection d;
      d.object_class = model_.object_class;
      d.vehicle_type = model_.vehicle_type;
      d.box = cv::Rect2f(float((hits_[i].x + obj.x * win.width) * s), float(top + (hits_[i].y + obj.y * win.height) * s),
                         float(obj.width * win_w), float(obj.height * win_h));
      if (constrained && !road->plausible(d.box, d.object_class)) continue;
      d.score = float(weights_[i] - model_.threshold);  // the margin, for now
      found_.push_back(d);
      windows_of_found_.emplace_back(float(hits_[i].x * s), float(top + hits_[i].y * s), float(win_w), float(win_h));
    }
  }
  if (!model_.verifier.empty()) {
    const cv::Mat& colour = verifier_image.empty() ? image : verifier_image;
    const bool grey = !model_.verifier_grey.empty() && !hasColour(colour);
    // A grey frame is verified on the grey image the first stage searched.
    verify(grey ? image : colour, grey);
  }
  // SVM margin above the threshold to 0..1: 0.5 at the threshold.
  for (Detection& d : found_) d.score = float(1.0 / (1.0 + std::exp(-2.0 * d.score)));
  suppressOverlaps(found_, s_.nms);
  out.insert(out.end(), found_.begin(), found_.end());
}

void HogDetector::verify(const cv::Mat& image, bool grey) {
  const std::vector<float>& verifier = grey ? model_.verifier_grey : model_.verifier;
  auto features = [&](const cv::Mat& crop) {
    if (grey)
      greyVerifierFeatures(crop, features_, verifier_scratch_);
    else
      verifierFeatures(crop, features_, verifier_scratch_);
  };
  // Best first-stage candidates first. A candidate that overlaps an accepted
  // box would lose to it in non-maximum suppression anyway, and one nearly
  // the same as a rejected window would be rejected too: neither is
  // verified. Nor is one overlapping a rejected window: a cluster of
  // first-stage hits gets one try, its best. The verifier is the dearest
  // step per window, and real scenery leaves dozens of clusters.
  order_.resize(found_.size());
  for (std::size_t i = 0; i < order_.size(); i++) order_[i] = int(i);
  std::sort(order_.begin(), order_.end(), [&](int a, int b) { return found_[std::size_t(a)].score > found_[std::size_t(b)].score; });
  accepted_.clear();
  rejected_.clear();
  const cv::Rect frame(0, 0, image.cols, image.rows);
  halves_built_ = 0;
  for (int i : order_) {
    Detection& d = found_[std::size_t(i)];
    const cv::Rect2f& w = windows_of_found_[std::size_t(i)];
    bool skip = false;
    for (int a : accepted_) skip = skip || intersectionOverUnion(found_[std::size_t(a)].box, d.box) > s_.nms;
    for (const cv::Rect2f& r : rejected_) skip = skip || intersectionOverUnion(r, w) > s_.nms;
    if (skip) continue;
    const cv::Rect window = cv::Rect(w) & frame;
    if (window.area() == 0) continue;
    int level = 0;
    while (std::min(window.width, window.height) >> (level + 1) >= kVerifierSide) level++;
    if (level == 0) {
      features(image(window));
    } else {
      const cv::Mat& small = half(image, level);
      const double f = 1.0 / double(1 << level);
      const int x0 = int(std::lround(window.x * f)), y0 = int(std::lround(window.y * f));
      const int x1 = int(std::lround(window.br().x * f)), y1 = int(std::lround(window.br().y * f));
      const cv::Rect cut = cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, small.cols, small.rows);
      if (cut.area() == 0) continue;
      features(small(cut));
    }
    verified_++;
    const double margin = linearMargin(verifier, features_);
    if (margin > 0) {
      d.score = float(margin);
      accepted_.push_back(i);
    } else {
      rejected_.push_back(w);
    }
  }
  std::vector<Detection> kept;
  kept.reserve(accepted_.size());
  for (int a : accepted_) kept.push_back(found_[std::size_t(a)]);
  found_.swap(kept);
}

const cv::Mat& HogDetector::half(const cv::Mat& image, int level) {
  if (int(halves_.size()) < level) halves_.resize(std::size_t(level));
  for (; halves_built_ < level; halves_built_++) {
    const cv::Mat& from = halves_built_ == 0 ? image : halves_[std::size_t(halves_built_ - 1)];
    // An exact 2:1 area resize: every pixel the mean of four.
    cv::resize(from, halves_[std::size_t(halves_built_)], cv::Size(from.cols / 2, from.rows / 2), 0, 0, cv::INTER_AREA);
  }
  return halves_[std::size_t(level - 1)];
}

double linearMargin(const std::vector<float>& w, const std::vector<float>& x) {
  double m = w.back();
  for (std::size_t i = 0; i < x.size(); i++) m += double(w[i]) * x[i];
  return m;
}

cv::HOGDescriptor verifierDescriptor() {
  return cv::HOGDescriptor(cv::Size(64, 64), cv::Size(16, 16), cv::Size(8, 8), cv::Size(8, 8), 9);
}

namespace {

// One 64x64 channel's part of the verifier's features: its HOG window, then
// a 32-bin histogram as fractions.
void appendChannel(const cv::Mat& channel, std::vector<float>& out, VerifierScratch& s) {
  s.grid.compute(channel);
  s.grid.appendWindow(0, 0, cv::Size(64, 64), out);
  float hist[32] = {};
  for (int y = 0; y < 64; y++)
    for (const uint8_t *p = channel.ptr(y), *e = p + 64; p < e; p++) hist[*p >> 3] += 1.0f / 4096;
  out.insert(out.end(), hist, hist + 32);
}

// A 16x16 thumbnail of `image` (every channel): the rough layout.
void appendThumbnail(const cv::Mat& image, std::vector<float>& out, VerifierScratch& s) {
  cv::resize(image, s.thumbnail, cv::Size(16, 16), 0, 0, cv::INTER_AREA);
  const int row = 16 * s.thumbnail.channels();
  for (int y = 0; y < 16; y++)
    for (const uint8_t *p = s.thumbnail.ptr(y), *e = p + row; p < e; p++) out.push_back(*p / 255.0f);
}

}  // namespace

void verifierFeatures(const cv::Mat& bgr, std::vector<float>& out, VerifierScratch& s) {
  out.clear();
  if (bgr.size() != cv::Size(64, 64))
    cv::resize(bgr, s.resized, cv::Size(64, 64), 0, 0, cv::INTER_AREA);
  else
    bgr.copyTo(s.resized);
  if (s.resized.channels() == 1) cv::cvtColor(s.resized, s.resized, cv::COLOR_GRAY2BGR);
  cv::cvtColor(s.resized, s.ycrcb, cv::COLOR_BGR2YCrCb);
  for (int c = 0; c < 3; c++) {
    cv::extractChannel(s.ycrcb, s.channel, c);
    appendChannel(s.channel, out, s);
  }
  appendThumbnail(s.ycrcb, out, s);
}

void greyVerifierFeatures(const cv::Mat& crop, std::vector<float>& out, VerifierScratch& s) {
  out.clear();
  const cv::Mat* grey = &crop;
  if (crop.channels() != 1) {
    cv::cvtColor(crop, s.ycrcb, cv::COLOR_BGR2GRAY);
    grey = &s.ycrcb;
  }
  if (grey->size() != cv::Size(64, 64))
    cv::resize(*grey, s.channel, cv::Size(64, 64), 0, 0, cv::INTER_AREA);
  else
    grey->copyTo(s.channel);
  appendChannel(s.channel, out, s);
  appendThumbnail(s.channel, out, s);
}

bool hasColour(const cv::Mat& image) {
  if (image.channels() == 1) return false;
  CV_Assert(image.type() == CV_8UC3);
  constexpr int kStep = 8, kTolerance = 4;
  long long samples = 0, coloured = 0;
  for (int y = kStep / 2; y < image.rows; y += kStep) {
    const uint8_t* row = image.ptr(y);
    for (int x = kStep / 2; x < image.cols; x += kStep, samples++) {
      const uint8_t* p = row + 3 * x;
      coloured += std::abs(p[0] - p[1]) > kTolerance || std::abs(p[1] - p[2]) > kTolerance;
    }
  }
  return coloured * 100 > samples;
}

double windowMargin(const HogWindowModel& m, const cv::HOGDescriptor& hog, const cv::Mat& crop,
                    std::vector<float>& f) {
  hog.compute(crop, f);
  return linearMargin(m.weights, f);
}

bool classifyCrop(const HogWindowModel& m, const cv::HOGDescriptor& hog, const cv::Mat& crop, std::vector<float>& f,
                  VerifierScratch& scratch, bool grey) {
  if (windowMargin(m, hog, crop, f) <= m.threshold) return false;
  if (grey && !m.verifier_grey.empty()) {
    greyVerifierFeatures(crop, f, scratch);
    return linearMargin(m.verifier_grey, f) > 0;
  }
  if (m.verifier.empty()) return true;
  verifierFeatures(crop, f, scratch);
  return linearMargin(m.verifier, f) > 0;
}

std::vector<float> trainLinearSvm(const cv::Mat& positives, const cv::Mat& negatives, double C) {
  cv::Mat samples, labels;
  cv::vconcat(positives, negatives, samples);
  labels.create(samples.rows, 1, CV_32S);
  labels.rowRange(0, positives.rows).setTo(1);
  labels.rowRange(positives.rows, samples.rows).setTo(-1);
  cv::Ptr<cv::ml::SVM> svm = cv::ml::SVM::create();
  svm->setType(cv::ml::SVM::C_SVC);
  svm->setKernel(cv::ml::SVM::LINEAR);
  svm->setC(C);
  svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, 20000, 1e-6));
  svm->train(samples, cv::ml::ROW_SAMPLE, labels);
  // A linear SVM keeps one compressed support vector: w . x - rho.
  const cv::Mat sv = svm->getSupportVectors();
  cv::Mat alpha, svidx;
  const double rho = svm->getDecisionFunction(0, alpha, svidx);
  std::vector<float> w(sv.ptr<float>(0), sv.ptr<float>(0) + sv.cols);
  w.push_back(float(-rho));
  // OpenCV's decision sign follows the order it met the classes: make the
  // weights positive for the positives.
  double mean = 0;
  for (int i = 0; i < positives.rows; i++)
    mean += linearMargin(w, std::vector<float>(positives.ptr<float>(i), positives.ptr<float>(i) + positives.cols));
  if (mean < 0)
    for (float& x : w) x = -x;
  return w;
}

}  // namespace ppd::det
