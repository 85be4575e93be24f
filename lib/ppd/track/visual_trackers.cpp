#include "ppd/track/visual_trackers.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ppd::track {

namespace {

constexpr int kMinSaturation = 40, kMinValue = 40;
// The region around a box: the search radius plus room for the scale test
// and, at init, the background ring.
constexpr double kRegionMargin = 0.15;
constexpr double kMaxWorkScale = 4.0;  // small boxes are enlarged at most this much

cv::Rect roundRect(const cv::Rect2d& r) {
  const int x0 = int(std::lround(r.x)), y0 = int(std::lround(r.y));
  const int x1 = int(std::lround(r.x + r.width)), y1 = int(std::lround(r.y + r.height));
  return {x0, y0, x1 - x0, y1 - y0};
}

bool finiteBox(const cv::Rect2f& b) {
  return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.width) && std::isfinite(b.height) &&
         b.width >= 1 && b.height >= 1;
}

}  // namespace

int colourBin(const cv::Vec3b& hsv) {
  if (hsv[1] >= kMinSaturation && hsv[2] >= kMinValue) return (std::min(179, int(hsv[0])) * 16 / 180) * 8 + hsv[1] * 8 / 256;
  return 16 * 8 + hsv[2] * 4 / 256;
}

cv::Rect VisualTracker::region(const cv::Rect2f& box, cv::Size frame) const {
  if (!finiteBox(box)) return {};
  const double mx = (p_.search + kRegionMargin) * box.width, my = (p_.search + kRegionMargin) * box.height;
  const cv::Rect r = roundRect(cv::Rect2d(box.x - mx, box.y - my, box.width + 2 * mx, box.height + 2 * my));
  return r & cv::Rect(cv::Point(0, 0), frame);
}

bool VisualTracker::workImage(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& box, cv::Mat& hsv,
                              cv::Rect2d& work_box, double& scale) {
  if (bgr.empty() || bgr.type() != CV_8UC3 || !finiteBox(box)) return false;
  // The part of the given pixels this box needs, in the patch's coordinates.
  const cv::Rect want = region(box, cv::Size(origin.x + bgr.cols, origin.y + bgr.rows));
  const cv::Rect have = (want - origin) & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (have.width < 2 || have.height < 2) return false;
  // Mostly outside what we can see: nothing to model or find.
  const cv::Rect2d inside = cv::Rect2d(box) & cv::Rect2d(origin.x + have.x, origin.y + have.y, have.width, have.height);
  if (inside.area() < 0.5 * double(box.area())) return false;
  scale = std::min(kMaxWorkScale, p_.work_height / double(box.height));
  const cv::Size size(std::max(2, int(std::lround(have.width * scale))), std::max(2, int(std::lround(have.height * scale))));
  // Area averaging only for moderate reductions: for large ones its cost
  // grows with the source pixels, and bilinear sampling is enough for colour statistics.
  cv::resize(bgr(have), resized_, size, 0, 0, scale < 1 && scale > 0.34 ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::cvtColor(resized_, hsv, cv::COLOR_BGR2HSV);
  const double sx = double(size.width) / have.width, sy = double(size.height) / have.height;
  work_box = cv::Rect2d((box.x - origin.x - have.x) * sx, (box.y - origin.y - have.y) * sy, box.width * sx,
                        box.height * sy);
  scale = sx;  // horizontal and vertical differ by rounding only
  work_origin_ = cv::Point2d(origin.x + have.x, origin.y + have.y);
  work_scale_y_ = sy;
  return true;
}

bool VisualTracker::init(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& box) {
  cv::Rect2d work_box;
  double scale = 0;
  ready_ = workImage(bgr, origin, box, hsv_, work_box, scale) && build(hsv_, work_box);
  return ready_;
}

bool VisualTracker::track(const cv::Mat& bgr, cv::Point origin, const cv::Rect2f& predicted, cv::Rect2f& found,
                          double& confidence) {
  confidence = 0;
  if (!ready_) return false;
  cv::Rect2d work_box, result;
  double scale = 0;
  if (!workImage(bgr, origin, predicted, hsv_, work_box, scale)) return false;
  if (!search(hsv_, work_box, result, confidence)) return false;
  found = cv::Rect2f(float(work_origin_.x + result.x / scale), float(work_origin_.y + result.y / work_scale_y_),
                     float(result.width / scale), float(result.height / work_scale_y_));
  return confidence >= p_.min_confidence;
}

// ---- partition-based histograms, equation 5 ---------------------------------

void PartitionHistogramTracker::densities(const cv::Mat& hsv) {
  bins_.create(hsv.size(), CV_8UC1);
  for (int k = 0; k < 2; k++) density_[k].create(hsv.size(), CV_32FC1);
  either_.create(hsv.size(), CV_32FC1);
  for (int y = 0; y < hsv.rows; y++) {
    const cv::Vec3b* in = hsv.ptr<cv::Vec3b>(y);
    uchar* b = bins_.ptr<uchar>(y);
    float *d0 = density_[0].ptr<float>(y), *d1 = density_[1].ptr<float>(y), *e = either_.ptr<float>(y);
    for (int x = 0; x < hsv.cols; x++) {
      const int c = colourBin(in[x]);
      b[x] = uchar(c);
      if (part_[0].empty()) continue;
      d0[x] = part_[0][c];
      d1[x] = part_[1][c];
      e[x] = std::max(d0[x], d1[x]);
    }
  }
  if (!part_[0].empty()) cv::integral(either_, integral_, CV_64F);
}

void PartitionHistogramTracker::makeKernel(int w, int h) {
  if (kernel_.cols == w && kernel_.rows == h) return;
  kernel_.create(h, w, CV_32FC1);
  kernel_sum_ = 0;
  for (int y = 0; y < h; y++) {
    const double dy = (y + 0.5 - h / 2.0) / (h / 2.0);
    float* k = kernel_.ptr<float>(y);
    for (int x = 0; x < w; x++) {
      const double dx = (x + 0.5 - w / 2.0) / (w / 2.0);
      k[x] = float(std::max(0.0, 1.0 - dx * dx - dy * dy));  // Epanechnikov profile
      kernel_sum_ += k[x];
    }
  }
}

double PartitionHistogramTracker::likelihood(const cv::Rect& box) const {
  if (kernel_.cols != box.width || kernel_.rows != box.height || !(kernel_sum_ > 0)) return 0;
  if ((box & cv::Rect(0, 0, either_.cols, either_.rows)) != box) return 0;
  const int split = box.height / 2;  // rows of the upper part
  double sum = 0;
  for (int y = 0; y < box.height; y++) {
    const float* d = density_[y < split ? 0 : 1].ptr<float>(box.y + y) + box.x;
    const float* k = kernel_.ptr<float>(y);
    float row = 0;
    for (int x = 0; x < box.width; x++) row += k[x] * d[x];
    sum += row;
  }
  return sum / kernel_sum_;
}

double PartitionHistogramTracker::ringMean(const cv::Rect& box) const {
  const int mx = std::max(1, box.width / 3), my = std::max(1, box.height / 4);
  const cv::Rect outer = cv::Rect(box.x - mx, box.y - my, box.width + 2 * mx, box.height + 2 * my) &
                         cv::Rect(0, 0, either_.cols, either_.rows);
  const cv::Rect inner = box & outer;
  const auto sum = [&](const cv::Rect& r) {
    return integral_.at<double>(r.y + r.height, r.x + r.width) - integral_.at<double>(r.y, r.x + r.width) -
           integral_.at<double>(r.y + r.height, r.x) + integral_.at<double>(r.y, r.x);
  };
  const double area = double(outer.area()) - inner.area();
  return area > 0 ? (sum(outer) - sum(inner)) / area : 0;
}

bool PartitionHistogramTracker::build(const cv::Mat& hsv, const cv::Rect2d& box) {
  const cv::Rect b = roundRect(box) & cv::Rect(0, 0, hsv.cols, hsv.rows);
  if (b.width < 2 || b.height < 2) return false;
  std::vector<double> h[3];
  for (auto& v : h) v.assign(kColourBins, 0.0);
  double n[3] = {0, 0, 0};
  const int split = b.y + b.height / 2;
  for (int y = 0; y < hsv.rows; y++) {
    const cv::Vec3b* in = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < hsv.cols; x++) {
      const int which = b.contains({x, y}) ? (y < split ? 0 : 1) : 2;
      h[which][colourBin(in[x])] += 1;
      n[which] += 1;
    }
  }
  for (int k = 0; k < 2; k++) {
    part_[k].assign(kColourBins, 0.0f);
    for (int c = 0; c < kColourBins; c++) {
      const double obj = h[k][c] / std::max(1.0, n[k]), bg = n[2] > 0 ? h[2][c] / n[2] : 0;
      // Bayes with equal priors; a colour met in neither part stays 0.
      part_[k][c] = obj + bg > 0 ? float(obj / (obj + bg + 1e-3)) : 0.0f;
    }
  }
  densities(hsv);
  makeKernel(b.width, b.height);
  model_likelihood_ = likelihood(b);
  return model_likelihood_ > 0;
}

bool PartitionHistogramTracker::search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found,
                                       double& confidence) {
  densities(hsv);
  const int w = std::max(2, int(std::lround(predicted.width))), h = std::max(2, int(std::lround(predicted.height)));
  if (w > hsv.cols || h > hsv.rows) return false;
  makeKernel(w, h);
  const int x0 = int(std::lround(predicted.x)), y0 = int(std::lround(predicted.y));
  const int rx = std::max(1, int(std::lround(p_.search * w))), ry = std::max(1, int(std::lround(p_.search * h)));
  const int xmin = std::max(0, x0 - rx), xmax = std::min(hsv.cols - w, x0 + rx);
  const int ymin = std::max(0, y0 - ry), ymax = std::min(hsv.rows - h, y0 + ry);
  if (xmin > xmax || ymin > ymax) return false;
  double best = -1;
  cv::Point at(x0, y0);
  const auto consider = [&](int x, int y) {
    const double l = likelihood({x, y, w, h});
    if (l > best) best = l, at = {x, y};
  };
  for (int y = ymin; y <= ymax; y += 2)
    for (int x = xmin; x <= xmax; x += 2) consider(x, y);
  const cv::Point coarse = at;
  for (int y = std::max(ymin, coarse.y - 1); y <= std::min(ymax, coarse.y + 1); y++)
    for (int x = std::max(xmin, coarse.x - 1); x <= std::min(xmax, coarse.x + 1); x++) consider(x, y);
  if (best <= 0) return false;

  cv::Rect2d result(at.x, at.y, w, h);
  if (p_.adapt_scale) {
    // Of three sizes about the same centre, the one standing out most from its surroundings.
    const double cx = at.x + w / 2.0, cy = at.y + h / 2.0;
    double best_contrast = best - ringMean({at.x, at.y, w, h});
    for (double s : {1 - p_.scale_step, 1 + p_.scale_step}) {
      const int sw = std::max(2, int(std::lround(w * s))), sh = std::max(2, int(std::lround(h * s)));
      const cv::Rect r(int(std::lround(cx - sw / 2.0)), int(std::lround(cy - sh / 2.0)), sw, sh);
      makeKernel(sw, sh);
      const double l = likelihood(r);
      if (l <= 0) continue;
      const double contrast = l - ringMean(r);
      if (contrast > best_contrast) best_contrast = contrast, result = cv::Rect2d(cx - w * s / 2, cy - h * s / 2, w * s, h * s);
    }
  }
  found = result;
  confidence = std::min(1.0, best / model_likelihood_);
  return true;
}

// ---- HSV template ------------------------------------------------------------

namespace {

// HSV (8-bit, OpenCV ranges) to the cone (S cos H, S sin H, V), each in [-1, 1] or [0, 1].
void toCone(const cv::Mat& hsv, cv::Mat& cone) {
  static const std::vector<cv::Vec2f> hue = [] {
    std::vector<cv::Vec2f> t(181);
    for (int h = 0; h <= 180; h++)
      t[h] = {float(std::cos(h * M_PI / 90.0) / 255.0), float(std::sin(h * M_PI / 90.0) / 255.0)};
    return t;
  }();
  cone.create(hsv.size(), CV_32FC3);
  for (int y = 0; y < hsv.rows; y++) {
    const cv::Vec3b* in = hsv.ptr<cv::Vec3b>(y);
    cv::Vec3f* out = cone.ptr<cv::Vec3f>(y);
    for (int x = 0; x < hsv.cols; x++) {
      const cv::Vec2f& t = hue[std::min(180, int(in[x][0]))];
      out[x] = {t[0] * in[x][1], t[1] * in[x][1], in[x][2] / 255.0f};
    }
  }
}

}  // namespace

bool HsvTemplateTracker::build(const cv::Mat& hsv, const cv::Rect2d& box) {
  const cv::Rect b = roundRect(box) & cv::Rect(0, 0, hsv.cols, hsv.rows);
  if (b.width < 3 || b.height < 3) return false;
  toCone(hsv(b), template_);
  return true;
}

double HsvTemplateTracker::difference(const cv::Mat& templ, int x, int y, double bound) const {
  // Sum of squared cone distances, given up once past `bound`.
  const int n = templ.cols * 3;
  double sum = 0;
  for (int r = 0; r < templ.rows; r++) {
    const float* a = templ.ptr<float>(r);
    const float* b = cone_.ptr<float>(y + r) + 3 * x;
    // Four partial sums, so that the compiler may vectorise.
    float part[4] = {0, 0, 0, 0};
    int i = 0;
    for (; i + 4 <= n; i += 4)
      for (int k = 0; k < 4; k++) {
        const float d = a[i + k] - b[i + k];
        part[k] += d * d;
      }
    for (; i < n; i++) part[0] += (a[i] - b[i]) * (a[i] - b[i]);
    sum += double(part[0]) + part[1] + part[2] + part[3];
    if (sum > bound) return sum;
  }
  return sum;
}

bool HsvTemplateTracker::search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found,
                                double& confidence) {
  toCone(hsv, cone_);
  const double inf = std::numeric_limits<double>::infinity();
  double best = inf;  // mean squared distance per pixel
  const cv::Point2d centre(predicted.x + predicted.width / 2, predicted.y + predicted.height / 2);
  // At the predicted size: every other place over the search area, then
  // the neighbours of the best. The other sizes only next to it.
  cv::Point at;
  cv::Size size;
  int step = 0;
  for (double s : {1.0, 1 - p_.scale_step, 1 + p_.scale_step}) {
    if (step++ && !p_.adapt_scale) break;
    const int tw = std::max(3, int(std::lround(predicted.width * s))), th = std::max(3, int(std::lround(predicted.height * s)));
    if (tw > cone_.cols || th > cone_.rows) continue;
    cv::resize(template_, scaled_, cv::Size(tw, th), 0, 0, cv::INTER_LINEAR);
    const double area = double(tw) * th;
    const cv::Point2d c = s == 1.0 ? centre : cv::Point2d(at.x + size.width / 2.0, at.y + size.height / 2.0);
    const int x0 = int(std::lround(c.x - tw / 2.0)), y0 = int(std::lround(c.y - th / 2.0));
    const int rx = s == 1.0 ? std::max(1, int(std::lround(p_.search * tw))) : 1;
    const int ry = s == 1.0 ? std::max(1, int(std::lround(p_.search * th))) : 1;
    const int xmin = std::max(0, x0 - rx), xmax = std::min(cone_.cols - tw, x0 + rx);
    const int ymin = std::max(0, y0 - ry), ymax = std::min(cone_.rows - th, y0 + ry);
    if (xmin > xmax || ymin > ymax) continue;
    double local = inf;
    cv::Point local_at;
    const auto consider = [&](int x, int y) {
      const double d = difference(scaled_, x, y, local * area) / area;
      if (d < local) local = d, local_at = {x, y};
    };
    const int stride = s == 1.0 ? 2 : 1;
    // The prediction first: a good bound early cuts most places short.
    consider(std::clamp(x0, xmin, xmax), std::clamp(y0, ymin, ymax));
    for (int y = ymin; y <= ymax; y += stride)
      for (int x = xmin; x <= xmax; x += stride) consider(x, y);
    if (stride > 1) {
      const cv::Point coarse = local_at;
      for (int y = std::max(ymin, coarse.y - 1); y <= std::min(ymax, coarse.y + 1); y++)
        for (int x = std::max(xmin, coarse.x - 1); x <= std::min(xmax, coarse.x + 1); x++) consider(x, y);
    }
    if (local < best) {
      best = local;
      at = local_at;
      size = cv::Size(tw, th);
    }
  }
  if (!std::isfinite(best)) return false;
  found = cv::Rect2d(at.x, at.y, size.width, size.height);
  confidence = p_.template_half_difference / (p_.template_half_difference + best);
  return true;
}

// ---- mean-shift baseline -----------------------------------------------------

namespace {

// Hue of the coloured pixels; grey ones (no reliable hue) are masked out.
void hueAndMask(const cv::Mat& hsv, cv::Mat& hue, cv::Mat& mask) {
  cv::extractChannel(hsv, hue, 0);
  cv::inRange(hsv, cv::Scalar(0, kMinSaturation, kMinValue), cv::Scalar(180, 256, 256), mask);
}

}  // namespace

bool MeanShiftTracker::build(const cv::Mat& hsv, const cv::Rect2d& box) {
  const cv::Rect b = roundRect(box) & cv::Rect(0, 0, hsv.cols, hsv.rows);
  if (b.width < 2 || b.height < 2) return false;
  cv::Mat hue, mask;
  hueAndMask(hsv(b), hue, mask);
  const int channels[] = {0}, sizes[] = {16};
  const float range[] = {0, 180};
  const float* ranges[] = {range};
  cv::calcHist(&hue, 1, channels, mask, histogram_, 1, sizes, ranges);
  cv::normalize(histogram_, histogram_, 0, 255, cv::NORM_MINMAX);
  cv::Mat back;
  cv::calcBackProject(&hue, 1, channels, histogram_, back, ranges);
  back.setTo(0, mask == 0);
  model_density_ = cv::mean(back)[0];
  return model_density_ > 0;
}

bool MeanShiftTracker::search(const cv::Mat& hsv, const cv::Rect2d& predicted, cv::Rect2d& found, double& confidence) {
  cv::Mat hue, mask;
  hueAndMask(hsv, hue, mask);
  const int channels[] = {0};
  const float range[] = {0, 180};
  const float* ranges[] = {range};
  cv::calcBackProject(&hue, 1, channels, histogram_, back_, ranges);
  back_.setTo(0, mask == 0);
  cv::Rect window = roundRect(predicted) & cv::Rect(0, 0, hsv.cols, hsv.rows);
  if (window.width < 2 || window.height < 2) return false;
  const cv::Size size = window.size();
  cv::meanShift(back_, window, cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 10, 1));
  if (window.size() != size) return false;
  found = cv::Rect2d(window);
  confidence = std::min(1.0, cv::mean(back_(window))[0] / model_density_);
  return true;
}

std::unique_ptr<VisualTracker> makeVisualTracker(VisualTrackerKind kind, const VisualTrackerParams& p) {
  switch (kind) {
    case VisualTrackerKind::PartitionHistogram: return std::make_unique<PartitionHistogramTracker>(p);
    case VisualTrackerKind::HsvTemplate: return std::make_unique<HsvTemplateTracker>(p);
    case VisualTrackerKind::MeanShift: return std::make_unique<MeanShiftTracker>(p);
  }
  return nullptr;
}

}  // namespace ppd::track
