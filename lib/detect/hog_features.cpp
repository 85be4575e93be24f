#include "ppd/detect/hog_features.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace ppd::det {

namespace {

constexpr int kCell = HogBlockGrid::kCell, kBlock = HogBlockGrid::kBlock, kBins = HogBlockGrid::kBins;
constexpr int kBlockFloats = HogBlockGrid::kBlockFloats;

// A pixel's vote in a block, along one axis: its offset j (0-15) in the
// block gives the Gaussian weight of the block (sigma = block size / 4, as
// OpenCV's default) times its bilinear share of cell 0 or 1 (the cell
// centres are 4 and 12). Both factors are separable, so x and y use the same
// table and the 2-D weight is the product.
struct AxisWeights {
  std::array<std::array<float, 2>, kBlock> w{};
  AxisWeights() {
    const double sigma = kBlock / 4.0;
    for (int j = 0; j < kBlock; j++) {
      const double d = j - 0.5 * kBlock;
      const double gauss = std::exp(-d * d / (2 * sigma * sigma));
      const double position = (j + 0.5) / kCell - 0.5;  // in cells
      for (int c = 0; c < 2; c++) w[std::size_t(j)][std::size_t(c)] = float(gauss * std::max(0.0, 1.0 - std::abs(position - c)));
    }
  }
};

const AxisWeights& axisWeights() {
  static const AxisWeights weights;
  return weights;
}

// OpenCV's index of a block cell's bin: cells column by column.
inline int cellOffset(int cx, int cy) { return (cx * 2 + cy) * kBins; }

// L2-Hys as cv::HOGDescriptor: L2 with a small floor, clipped at 0.2, again L2.
void normaliseBlock(float* h) {
  float sum = 0;
  for (int i = 0; i < kBlockFloats; i++) sum += h[i] * h[i];
  float scale = 1.0f / (std::sqrt(sum) + 0.1f * kBlockFloats);
  sum = 0;
  for (int i = 0; i < kBlockFloats; i++) {
    h[i] = std::min(h[i] * scale, 0.2f);
    sum += h[i] * h[i];
  }
  scale = 1.0f / (std::sqrt(sum) + 1e-3f);
  for (int i = 0; i < kBlockFloats; i++) h[i] *= scale;
}

inline int reflect101(int i, int n) { return i < 0 ? std::min(-i, n - 1) : i >= n ? std::max(2 * n - 2 - i, 0) : i; }

}  // namespace

bool HogBlockGrid::supports(cv::Size block, cv::Size block_stride, cv::Size cell, int bins) {
  return block == cv::Size(kBlock, kBlock) && block_stride == cv::Size(kStride, kStride) &&
         cell == cv::Size(kCell, kCell) && bins == kBins;
}

void HogBlockGrid::gradientRow(const cv::Mat& image, int y) {
  const int w = image.cols, ch = image.channels();
  const uint8_t* up = image.ptr(reflect101(y - 1, image.rows));
  const uint8_t* mid = image.ptr(y);
  const uint8_t* down = image.ptr(reflect101(y + 1, image.rows));
  float* dx = dx_.data() + std::size_t(y) * std::size_t(w);
  float* dy = dy_.data() + std::size_t(y) * std::size_t(w);
  // The first and last columns reflect: their neighbours across are the same pixel.
  auto at = [&](int x, int c, float& gx, float& gy) {
    const int left = reflect101(x - 1, w) * ch + c, right = reflect101(x + 1, w) * ch + c, i = x * ch + c;
    gx = float(int(mid[right]) - int(mid[left]));
    gy = float(int(down[i]) - int(up[i]));
  };
  if (ch == 1) {
    for (int x = 1; x + 1 < w; x++) {
      dx[x] = float(int(mid[x + 1]) - int(mid[x - 1]));
      dy[x] = float(int(down[x]) - int(up[x]));
    }
    at(0, 0, dx[0], dy[0]);
    at(w - 1, 0, dx[w - 1], dy[w - 1]);
    return;
  }
  // Colour: the channel of the strongest gradient.
  auto strongest = [&](int x) {
    float best_dx = 0, best_dy = 0, best = -1;
    for (int c = 0; c < 3; c++) {
      float gx, gy;
      at(x, c, gx, gy);
      const float m = gx * gx + gy * gy;
      if (m > best) {
        best = m;
        best_dx = gx;
        best_dy = gy;
      }
    }
    dx[x] = best_dx;
    dy[x] = best_dy;
  };
  for (int x = 1; x + 1 < w; x++) {
    const uint8_t *l = mid + 3 * (x - 1), *r = mid + 3 * (x + 1), *u = up + 3 * x, *d = down + 3 * x;
    float bx = float(int(r[0]) - int(l[0])), by = float(int(d[0]) - int(u[0]));
    float best = bx * bx + by * by;
    for (int c = 1; c < 3; c++) {
      const float gx = float(int(r[c]) - int(l[c])), gy = float(int(d[c]) - int(u[c]));
      const float m = gx * gx + gy * gy;
      const bool stronger = m > best;
      best = stronger ? m : best;
      bx = stronger ? gx : bx;
      by = stronger ? gy : by;
    }
    dx[x] = bx;
    dy[x] = by;
  }
  strongest(0);
  strongest(w - 1);
}

void HogBlockGrid::compute(const cv::Mat& image) {
  CV_Assert(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3));
  const int w = image.cols, h = image.rows;
  cols_ = w >= kBlock ? (w - kBlock) / kStride + 1 : 0;
  rows_ = h >= kBlock ? (h - kBlock) / kStride + 1 : 0;
  blocks_.assign(std::size_t(cols_) * std::size_t(rows_) * kBlockFloats, 0.0f);
  if (cols_ == 0 || rows_ == 0) return;
  const AxisWeights& aw = axisWeights();
  const int used_w = (cols_ - 1) * kStride + kBlock, used_h = (rows_ - 1) * kStride + kBlock;
  // The gradients of every used row first, then their polar form in one
  // call: cv::cartToPolar's per-call cost exceeds a short row's work.
  const std::size_t n = std::size_t(w) * std::size_t(used_h);
  dx_.resize(n);
  dy_.resize(n);
  magnitude_.resize(n);
  angle_.resize(n);
  bin_.resize(std::size_t(w));
  vote_.resize(std::size_t(w));
  upper_vote_.resize(std::size_t(w));
  row_votes_.resize(std::size_t(cols_) * 2 * kBins);
  for (int y = 0; y < used_h; y++) gradientRow(image, y);
  {
    cv::Mat dx(used_h, w, CV_32F, dx_.data()), dy(used_h, w, CV_32F, dy_.data());
    cv::Mat magnitude(used_h, w, CV_32F, magnitude_.data()), angle(used_h, w, CV_32F, angle_.data());
    cv::cartToPolar(dx, dy, magnitude, angle, false);
  }
  const float bins_per_radian = float(kBins / CV_PI);
  for (int y = 0; y < used_h; y++) {
    const float* angle = angle_.data() + std::size_t(y) * std::size_t(w);
    const float* magnitude = magnitude_.data() + std::size_t(y) * std::size_t(w);
    // Each pixel's two orientation votes (bin and weight of the lower, the
    // upper bin takes the rest).
    for (int x = 0; x < used_w; x++) {
      const float a = angle[x] * bins_per_radian - 0.5f;  // -0.5 to 17.5
      const int lower = int(a + 1.0f) - 1;                               // floor
      const float share = a - float(lower);
      const float m = magnitude[x];
      // Unsigned gradients: angles past pi fold onto the same bins.
      bin_[std::size_t(x)] = lower < 0 ? lower + kBins : lower >= kBins ? lower - kBins : lower;
      vote_[std::size_t(x)] = m * (1.0f - share);
      upper_vote_[std::size_t(x)] = m * share;
    }
    // Across: the votes into the two cell columns of each block; a block
    // spans 16 pixels, the first 4 voting into its first cell only, the last
    // 4 into its second only.
    std::fill(row_votes_.begin(), row_votes_.end(), 0.0f);
    for (int bx = 0; bx < cols_; bx++) {
      float* first = row_votes_.data() + std::size_t(bx) * 2 * kBins;
      float* second = first + kBins;
      const int x0 = bx * kStride;
      auto vote = [&](float* cell, int j) {
        const int x = x0 + j, b0 = bin_[std::size_t(x)];
        const float wgt = aw.w[std::size_t(j)][cell == first ? 0 : 1];
        cell[b0] += wgt * vote_[std::size_t(x)];
        cell[b0 + 1 == kBins ? 0 : b0 + 1] += wgt * upper_vote_[std::size_t(x)];
      };
      for (int j = 0; j < kBlock - kCell / 2; j++) vote(first, j);
      for (int j = kCell / 2; j < kBlock; j++) vote(second, j);
    }
    // Down: this row into the cell rows of the (up to) two block rows it lies in.
    const int by = y / kStride, i = y % kStride;
    for (int k = 0; k < 2; k++) {
      const int block_row = by - k, offset = i + k * kStride;
      if (block_row < 0 || block_row >= rows_) continue;
      float* dst_row = blocks_.data() + std::size_t(block_row) * std::size_t(cols_) * kBlockFloats;
      for (int cy = 0; cy < 2; cy++) {
        const float wgt = aw.w[std::size_t(offset)][std::size_t(cy)];
        if (wgt == 0) continue;
        for (int bx = 0; bx < cols_; bx++) {
          const float* src = row_votes_.data() + std::size_t(bx) * 2 * kBins;
          float* dst = dst_row + std::size_t(bx) * kBlockFloats;
          for (int cx = 0; cx < 2; cx++)
            for (int b = 0; b < kBins; b++) dst[cellOffset(cx, cy) + b] += wgt * src[cx * kBins + b];
        }
      }
    }
  }
  for (std::size_t b = 0; b < blocks_.size(); b += kBlockFloats) normaliseBlock(blocks_.data() + b);
}

void HogBlockGrid::appendWindow(int bx, int by, cv::Size window, std::vector<float>& out) const {
  const int across = (window.width - kBlock) / kStride + 1, down = (window.height - kBlock) / kStride + 1;
  CV_Assert(bx >= 0 && by >= 0 && bx + across <= cols_ && by + down <= rows_);
  // OpenCV's descriptor runs down each column of blocks, column by column.
  for (int a = 0; a < across; a++)
    for (int b = 0; b < down; b++) {
      const float* h = block(bx + a, by + b);
      out.insert(out.end(), h, h + kBlockFloats);
    }
}

HogWindowScorer::HogWindowScorer(const std::vector<float>& weights, cv::Size window)
    : cols_((window.width - kBlock) / HogBlockGrid::kStride + 1),
      rows_((window.height - kBlock) / HogBlockGrid::kStride + 1) {
  const std::size_t n = std::size_t(cols_) * std::size_t(rows_) * kBlockFloats;
  CV_Assert(weights.size() == n + 1);
  weights_.resize(n);
  // From OpenCV's column-major order of blocks to the grid's row-major one.
  for (int a = 0; a < cols_; a++)
    for (int b = 0; b < rows_; b++)
      std::copy_n(weights.begin() + std::ptrdiff_t((a * rows_ + b) * kBlockFloats), kBlockFloats,
                  weights_.begin() + std::ptrdiff_t((b * cols_ + a) * kBlockFloats));
  bias_ = weights.back();
}

float HogWindowScorer::margin(const HogBlockGrid& grid, int bx, int by) const {
  const int span = cols_ * kBlockFloats;  // a row of the window's blocks lies contiguous in the grid
  float sum = bias_;
#if CV_SIMD128
  cv::v_float32x4 acc0 = cv::v_setzero_f32(), acc1 = cv::v_setzero_f32();
  for (int b = 0; b < rows_; b++) {
    const float* x = grid.block(bx, by + b);
    const float* wt = weights_.data() + std::size_t(b) * std::size_t(span);
    int i = 0;
    for (; i + 8 <= span; i += 8) {
      acc0 = cv::v_fma(cv::v_load(x + i), cv::v_load(wt + i), acc0);
      acc1 = cv::v_fma(cv::v_load(x + i + 4), cv::v_load(wt + i + 4), acc1);
    }
    for (; i < span; i++) sum += x[i] * wt[i];
  }
  sum += cv::v_reduce_sum(acc0 + acc1);
#else
  for (int b = 0; b < rows_; b++) {
    const float* x = grid.block(bx, by + b);
    const float* wt = weights_.data() + std::size_t(b) * std::size_t(span);
    for (int i = 0; i < span; i++) sum += x[i] * wt[i];
  }
#endif
  return sum;
}

}  // namespace ppd::det
