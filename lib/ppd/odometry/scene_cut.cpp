#include "ppd/odometry/scene_cut.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ppd::odo {

namespace {

// Rows of the small copy: the frame's aspect ratio, at least 16.
int smallRows(cv::Size frame, int cols) {
  const int rows = int(std::lround(double(cols) * frame.height / frame.width));
  return std::clamp(rows, 16, 4 * cols);
}

// Sums over rectangles of an image and of its square, O(1) each.
void integrate(const std::vector<float>& img, int w, int h, std::vector<double>& s,
               std::vector<double>& ss) {
  const std::size_t W = std::size_t(w) + 1;
  s.assign(W * (h + 1), 0.0);
  ss.assign(W * (h + 1), 0.0);
  for (int y = 0; y < h; y++) {
    double row = 0, row2 = 0;
    for (int x = 0; x < w; x++) {
      const double v = img[std::size_t(y) * w + x];
      row += v;
      row2 += v * v;
      s[(y + 1) * W + x + 1] = s[y * W + x + 1] + row;
      ss[(y + 1) * W + x + 1] = ss[y * W + x + 1] + row2;
    }
  }
}

double rectSum(const std::vector<double>& s, int w, int x0, int y0, int x1, int y1) {
  const std::size_t W = std::size_t(w) + 1;
  return s[y1 * W + x1] - s[y0 * W + x1] - s[y1 * W + x0] + s[y0 * W + x0];
}

}  // namespace

// 1 - the best zero-mean normalised cross-correlation of a and b over shifts
// of up to max_shift pixels each way, each over its own overlap: b(x + dx,
// y + dy) against a(x, y).
double SceneCutDetector::distance(const Plane& a, const Plane& b) const {
  const int w = a.w, h = a.h, r = p_.max_shift;
  double best = -1;
  bool any = false;
  for (int dy = -r; dy <= r; dy++) {
    for (int dx = -r; dx <= r; dx++) {
      const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
      const int y0 = std::max(0, -dy), y1 = std::min(h, h - dy);
      if (x1 - x0 < 4 || y1 - y0 < 4) continue;
      double sab = 0;
      for (int y = y0; y < y1; y++) {
        const float* pa = a.px.data() + std::size_t(y) * w;
        const float* pb = b.px.data() + std::size_t(y + dy) * w + dx;
        float row = 0;  // one row of the small copy: float is exact enough
        for (int x = x0; x < x1; x++) row += pa[x] * pb[x];
        sab += row;
      }
      const double n = double(x1 - x0) * (y1 - y0);
      const double sa = rectSum(a.sum, w, x0, y0, x1, y1);
      const double saa = rectSum(a.sum2, w, x0, y0, x1, y1);
      const double sb = rectSum(b.sum, w, x0 + dx, y0 + dy, x1 + dx, y1 + dy);
      const double sbb = rectSum(b.sum2, w, x0 + dx, y0 + dy, x1 + dx, y1 + dy);
      const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
      if (!(va > 1e-6 * n && vb > 1e-6 * n)) continue;  // no contrast in this overlap
      const double c = (sab - sa * sb / n) / std::sqrt(va * vb);
      best = any ? std::max(best, c) : c;
      any = true;
    }
  }
  return any ? 1.0 - std::clamp(best, -1.0, 1.0) : 1.0;
}

SceneCutDetector::SceneCutDetector(const SceneCutParams& p) : p_(p) {
  if (p_.width < 16) p_.width = 16;
  if (p_.max_shift < 0) p_.max_shift = 0;
  if (p_.history < 1) p_.history = 1;
  p_.min_history = std::clamp(p_.min_history, 1, p_.history);
  hist_i_.assign(std::size_t(p_.history), 0.0);
  hist_g_.assign(std::size_t(p_.history), 0.0);
  hist_dt_.assign(std::size_t(p_.history), 0.0);
  scratch_.reserve(std::size_t(p_.history));
}

void SceneCutDetector::reset() {
  have_prev_ = false;
  hist_n_ = hist_head_ = 0;
  frames_ = 0;
}

void SceneCutDetector::prepare(Prepared& out) {
  const int w = small_.cols, h = small_.rows;
  Plane& in = out.intensity;
  Plane& gr = out.gradient;
  in.w = w;
  in.h = h;
  in.px.resize(std::size_t(w) * h);
  gr.w = w - 2;
  gr.h = h - 2;
  gr.px.resize(std::size_t(gr.w) * gr.h);
  for (int y = 0; y < h; y++) {
    const uchar* row = small_.ptr<uchar>(y);
    float* dst = in.px.data() + std::size_t(y) * w;
    for (int x = 0; x < w; x++) dst[x] = row[x];
  }
  // Gradient magnitude by central differences, inside the border.
  const float* v = in.px.data();
  for (int y = 1; y < h - 1; y++) {
    float* dst = gr.px.data() + std::size_t(y - 1) * gr.w;
    for (int x = 1; x < w - 1; x++) {
      const float gx = v[std::size_t(y) * w + x + 1] - v[std::size_t(y) * w + x - 1];
      const float gy = v[std::size_t(y + 1) * w + x] - v[std::size_t(y - 1) * w + x];
      dst[x - 1] = std::sqrt(gx * gx + gy * gy);
    }
  }
  integrate(in.px, in.w, in.h, in.sum, in.sum2);
  integrate(gr.px, gr.w, gr.h, gr.sum, gr.sum2);
  const double n = double(w) * h;
  const double mean = rectSum(in.sum, w, 0, 0, w, h) / n;
  const double var = rectSum(in.sum2, w, 0, 0, w, h) / n - mean * mean;
  out.flat = std::sqrt(std::max(0.0, var)) < p_.flat_stddev;
}

double SceneCutDetector::median(const std::vector<double>& ring, int last) {
  // The `last` entries before the head, oldest first (order does not matter).
  scratch_.clear();
  for (int k = 1; k <= last; k++)
    scratch_.push_back(ring[std::size_t((hist_head_ - k + p_.history) % p_.history)]);
  auto mid = scratch_.begin() + last / 2;
  std::nth_element(scratch_.begin(), mid, scratch_.end());
  return *mid;
}

double SceneCutDetector::reference(const std::vector<double>& ring, double floor) {
  const int recent = std::min(hist_n_, p_.recent);
  return std::max({floor, median(ring, hist_n_), recent > 0 ? median(ring, recent) : 0.0});
}

void SceneCutDetector::remember(double intensity, double gradient, double dt) {
  hist_i_[std::size_t(hist_head_)] = intensity;
  hist_g_[std::size_t(hist_head_)] = gradient;
  hist_dt_[std::size_t(hist_head_)] = dt;
  hist_head_ = (hist_head_ + 1) % p_.history;
  hist_n_ = std::min(hist_n_ + 1, p_.history);
}

SceneCut SceneCutDetector::push(const cv::Mat& gray, double dt) {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw std::invalid_argument("SceneCutDetector: an 8-bit single-channel image is needed");
  SceneCut r;
  if (gray.size() != input_) {
    // Another size is another stream: nothing to compare with.
    input_ = gray.size();
    small_.create(smallRows(input_, p_.width), p_.width, CV_8UC1);
    row_step_ = std::max(1, input_.height / (5 * small_.rows));
    reset();
  }
  frames_++;
  // Every row_step_-th row is enough for the average of a cell (5 or more
  // rows each) and costs a fraction of the whole frame.
  const cv::Mat rows(gray.rows / row_step_, gray.cols, CV_8UC1, const_cast<uchar*>(gray.data),
                     gray.step[0] * std::size_t(row_step_));
  cv::resize(rows, small_, small_.size(), 0, 0, cv::INTER_AREA);
  prepare(cur_);
  if (!have_prev_) {
    std::swap(prev_, cur_);
    have_prev_ = true;
    return r;
  }

  if (prev_.flat && cur_.flat) {
    r.intensity = r.gradient = 0;  // no picture in either: nothing jumped
  } else if (prev_.flat || cur_.flat) {
    r.intensity = r.gradient = 1;  // a picture from nothing or into nothing
  } else {
    r.intensity = distance(prev_.intensity, cur_.intensity);
    r.gradient = distance(prev_.gradient, cur_.gradient);
  }

  // How many usual steps this one is (at least one): the median of the
  // known step times is the usual one.
  double steps = 1;
  if (dt > 0 && hist_n_ > 0) {
    const double usual = median(hist_dt_, hist_n_);
    if (usual > 0) steps = std::sqrt(std::max(1.0, dt / usual));
  }
  const double per_i = r.intensity / steps, per_g = r.gradient / steps;
  if (hist_n_ >= p_.min_history) {
    const double ref_i = reference(hist_i_, p_.floor_intensity);
    const double ref_g = reference(hist_g_, p_.floor_gradient);
    r.decided = true;
    // Both distances against their references, and the intensity distance
    // against min_distance on the same scale: a cut when all exceed `ratio`.
    r.score = std::min({per_i / ref_i, per_g / ref_g, p_.ratio * per_i / p_.min_distance});
    r.cut = r.score > p_.ratio;
  }
  if (r.cut)
    hist_n_ = hist_head_ = 0;  // a new shot: its own motion from here
  else
    remember(per_i, per_g, dt > 0 ? dt : 0);
  std::swap(prev_, cur_);
  return r;
}

}  // namespace ppd::odo
