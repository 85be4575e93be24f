#include "ppd/detect/hog_features.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace ppd::det {

namespace {

constexpr int kCell = HogBlockGrid::kCell, kBlock = HogBlockGrid::kBlock, kBins = HogBlockGrid::kBins;
constexpr int kBlockFloats = HogBlockGrid::kBlockFloats;
constexpr int kCopies = 4;  // of one row's votes: see compute()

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
  static_assert(kBlockFloats % 4 == 0, "a block is whole vectors of 4");
#if CV_SIMD128
  // Branch-free: a scalar min mispredicts on every other value.
  cv::v_float32x4 acc = cv::v_setzero_f32();
  for (int i = 0; i < kBlockFloats; i += 4) {
    const cv::v_float32x4 v = cv::v_load(h + i);
    acc = cv::v_muladd(v, v, acc);
  }
  const cv::v_float32x4 scale = cv::v_setall_f32(1.0f / (std::sqrt(cv::v_reduce_sum(acc)) + 0.1f * kBlockFloats));
  const cv::v_float32x4 clip = cv::v_setall_f32(0.2f);
  acc = cv::v_setzero_f32();
  for (int i = 0; i < kBlockFloats; i += 4) {
    const cv::v_float32x4 v = cv::v_min(cv::v_load(h + i) * scale, clip);
    cv::v_store(h + i, v);
    acc = cv::v_muladd(v, v, acc);
  }
  const cv::v_float32x4 rescale = cv::v_setall_f32(1.0f / (std::sqrt(cv::v_reduce_sum(acc)) + 1e-3f));
  for (int i = 0; i < kBlockFloats; i += 4) cv::v_store(h + i, cv::v_load(h + i) * rescale);
#else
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
#endif
}

// dst[i] += w src[i], i < n.
void addScaled(float* dst, const float* src, float w, int n) {
  int i = 0;
#if CV_SIMD128
  const cv::v_float32x4 vw = cv::v_setall_f32(w);
  for (; i + 8 <= n; i += 8) {
    cv::v_store(dst + i, cv::v_muladd(cv::v_load(src + i), vw, cv::v_load(dst + i)));
    cv::v_store(dst + i + 4, cv::v_muladd(cv::v_load(src + i + 4), vw, cv::v_load(dst + i + 4)));
  }
#endif
  for (; i < n; i++) dst[i] += w * src[i];
}

inline int reflect101(int i, int n) { return i < 0 ? std::min(-i, n - 1) : i >= n ? std::max(2 * n - 2 - i, 0) : i; }

}  // namespace

bool HogBlockGrid::supports(cv::Size block, cv::Size block_stride, cv::Size cell, int bins) {
  return block == cv::Size(kBlock, kBlock) && block_stride == cv::Size(kStride, kStride) &&
         cell == cv::Size(kCell, kCell) && bins == kBins;
}

void HogBlockGrid::gradientRow(const cv::Mat& image, int y, HogGridScratch& t) const {
  const int w = image.cols, ch = image.channels();
  const uint8_t* up = image.ptr(reflect101(y - 1, image.rows));
  const uint8_t* mid = image.ptr(y);
  const uint8_t* down = image.ptr(reflect101(y + 1, image.rows));
  float* dx = t.dx.data() + std::size_t(y) * std::size_t(w);
  float* dy = t.dy.data() + std::size_t(y) * std::size_t(w);
  // The first and last columns reflect: their neighbours across are the same pixel.
  auto at = [&](int x, int c, float& gx, float& gy) {
    const int left = reflect101(x - 1, w) * ch + c, right = reflect101(x + 1, w) * ch + c, i = x * ch + c;
    gx = float(int(mid[right]) - int(mid[left]));
    gy = float(int(down[i]) - int(up[i]));
  };
  if (ch == 1) {
    int x = 1;
#if CV_SIMD128
    // 16 pixels at a time; the differences of 8-bit values are exact in 16 bits.
    for (; x + 17 <= w; x += 16) {
      cv::v_uint16x8 l[2], r[2], u[2], d[2];
      cv::v_expand(cv::v_load(mid + x - 1), l[0], l[1]);
      cv::v_expand(cv::v_load(mid + x + 1), r[0], r[1]);
      cv::v_expand(cv::v_load(up + x), u[0], u[1]);
      cv::v_expand(cv::v_load(down + x), d[0], d[1]);
      for (int h = 0; h < 2; h++) {
        const cv::v_int16x8 gx = cv::v_reinterpret_as_s16(r[h]) - cv::v_reinterpret_as_s16(l[h]);
        const cv::v_int16x8 gy = cv::v_reinterpret_as_s16(d[h]) - cv::v_reinterpret_as_s16(u[h]);
        cv::v_int32x4 gx32[2], gy32[2];
        cv::v_expand(gx, gx32[0], gx32[1]);
        cv::v_expand(gy, gy32[0], gy32[1]);
        for (int q = 0; q < 2; q++) {
          cv::v_store(dx + x + 8 * h + 4 * q, cv::v_cvt_f32(gx32[q]));
          cv::v_store(dy + x + 8 * h + 4 * q, cv::v_cvt_f32(gy32[q]));
        }
      }
    }
#endif
    for (; x + 1 < w; x++) {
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
  int x = 1;
#if CV_SIMD128
  // 16 pixels at a time, channels split by the loads. Per pixel the squared
  // magnitude of each channel's gradient (a pairwise dot product of the
  // interleaved dx, dy), and the first strongest channel wins, as below.
  for (; x + 17 <= w; x += 16) {
    cv::v_uint8x16 l[3], r[3], u[3], d[3];
    cv::v_load_deinterleave(mid + 3 * (x - 1), l[0], l[1], l[2]);
    cv::v_load_deinterleave(mid + 3 * (x + 1), r[0], r[1], r[2]);
    cv::v_load_deinterleave(up + 3 * x, u[0], u[1], u[2]);
    cv::v_load_deinterleave(down + 3 * x, d[0], d[1], d[2]);
    cv::v_int32x4 best_m[4], best_gx[4], best_gy[4];
    for (int c = 0; c < 3; c++) {
      cv::v_uint16x8 l16[2], r16[2], u16[2], d16[2];
      cv::v_expand(l[c], l16[0], l16[1]);
      cv::v_expand(r[c], r16[0], r16[1]);
      cv::v_expand(u[c], u16[0], u16[1]);
      cv::v_expand(d[c], d16[0], d16[1]);
      for (int h = 0; h < 2; h++) {
        const cv::v_int16x8 gx = cv::v_reinterpret_as_s16(r16[h]) - cv::v_reinterpret_as_s16(l16[h]);
        const cv::v_int16x8 gy = cv::v_reinterpret_as_s16(d16[h]) - cv::v_reinterpret_as_s16(u16[h]);
        cv::v_int16x8 z[2];
        cv::v_zip(gx, gy, z[0], z[1]);
        cv::v_int32x4 gx32[2], gy32[2];
        cv::v_expand(gx, gx32[0], gx32[1]);
        cv::v_expand(gy, gy32[0], gy32[1]);
        for (int q = 0; q < 2; q++) {
          const int i = 2 * h + q;
          const cv::v_int32x4 m = cv::v_dotprod(z[q], z[q]);
          if (c == 0) {
            best_m[i] = m;
            best_gx[i] = gx32[q];
            best_gy[i] = gy32[q];
          } else {
            const cv::v_int32x4 stronger = m > best_m[i];
            best_m[i] = cv::v_select(stronger, m, best_m[i]);
            best_gx[i] = cv::v_select(stronger, gx32[q], best_gx[i]);
            best_gy[i] = cv::v_select(stronger, gy32[q], best_gy[i]);
          }
        }
      }
    }
    for (int i = 0; i < 4; i++) {
      cv::v_store(dx + x + 4 * i, cv::v_cvt_f32(best_gx[i]));
      cv::v_store(dy + x + 4 * i, cv::v_cvt_f32(best_gy[i]));
    }
  }
#endif
  for (; x + 1 < w; x++) {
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

void HogBlockGrid::compute(const cv::Mat& image, HogGridScratch& t) {
  CV_Assert(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3));
  const int w = image.cols, h = image.rows;
  cols_ = w >= kBlock ? (w - kBlock) / kStride + 1 : 0;
  rows_ = h >= kBlock ? (h - kBlock) / kStride + 1 : 0;
  blocks_.resize(std::size_t(cols_) * std::size_t(rows_) * kBlockFloats);
  if (cols_ == 0 || rows_ == 0) return;
  t.cell_rows.assign(blocks_.size(), 0.0f);
  const AxisWeights& aw = axisWeights();
  const int used_w = (cols_ - 1) * kStride + kBlock, used_h = (rows_ - 1) * kStride + kBlock;
  // The gradients of every used row first, then their polar form in one
  // call: cv::cartToPolar's per-call cost exceeds a short row's work.
  const std::size_t n = std::size_t(w) * std::size_t(used_h);
  t.dx.resize(n);
  t.dy.resize(n);
  t.magnitude.resize(n);
  t.angle.resize(n);
  t.bin.resize(std::size_t(w));
  t.vote.resize(std::size_t(w));
  t.upper_vote.resize(std::size_t(w));
  t.upper_bin.resize(std::size_t(w));
  t.row_votes.resize(std::size_t(kCopies) * std::size_t(cols_) * 2 * kBins);
  for (int y = 0; y < used_h; y++) gradientRow(image, y, t);
  {
    cv::Mat dx(used_h, w, CV_32F, t.dx.data()), dy(used_h, w, CV_32F, t.dy.data());
    cv::Mat magnitude(used_h, w, CV_32F, t.magnitude.data()), angle(used_h, w, CV_32F, t.angle.data());
    cv::cartToPolar(dx, dy, magnitude, angle, false);
  }
  const float bins_per_radian = float(kBins / CV_PI);
  for (int y = 0; y < used_h; y++) {
    const float* angle = t.angle.data() + std::size_t(y) * std::size_t(w);
    const float* magnitude = t.magnitude.data() + std::size_t(y) * std::size_t(w);
    // Each pixel's two orientation votes (bin and weight of the lower, the
    // upper bin takes the rest).
    int x = 0;
#if CV_SIMD128
    {
      const cv::v_float32x4 per_radian = cv::v_setall_f32(bins_per_radian), half = cv::v_setall_f32(0.5f),
                            one = cv::v_setall_f32(1.0f);
      const cv::v_int32x4 bins = cv::v_setall_s32(kBins), zero = cv::v_setzero_s32();
      for (; x + 4 <= used_w; x += 4) {
        const cv::v_float32x4 a = cv::v_load(angle + x) * per_radian - half;
        const cv::v_int32x4 lower = cv::v_floor(a);
        const cv::v_float32x4 share = a - cv::v_cvt_f32(lower);
        const cv::v_float32x4 m = cv::v_load(magnitude + x);
        // lower is -1 to 17: fold past either end.
        const cv::v_int32x4 folded = lower + (bins & (lower < zero)) - (bins & (lower >= bins));
        cv::v_store(t.bin.data() + x, folded);
        const cv::v_int32x4 next = folded + cv::v_setall_s32(1);
        cv::v_store(t.upper_bin.data() + x, next - (bins & (next == bins)));
        cv::v_store(t.vote.data() + x, m * (one - share));
        cv::v_store(t.upper_vote.data() + x, m * share);
      }
    }
#endif
    for (; x < used_w; x++) {
      const float a = angle[x] * bins_per_radian - 0.5f;  // -0.5 to 17.5
      const int lower = int(a + 1.0f) - 1;                               // floor
      const float share = a - float(lower);
      const float m = magnitude[x];
      // Unsigned gradients: angles past pi fold onto the same bins.
      t.bin[std::size_t(x)] = lower < 0 ? lower + kBins : lower >= kBins ? lower - kBins : lower;
      t.upper_bin[std::size_t(x)] = t.bin[std::size_t(x)] + 1 == kBins ? 0 : t.bin[std::size_t(x)] + 1;
      t.vote[std::size_t(x)] = m * (1.0f - share);
      t.upper_vote[std::size_t(x)] = m * share;
    }
    // Across: the votes into the two cell columns of each block; a block
    // spans 16 pixels, the first 4 voting into its first cell only, the last
    // 4 into its second only. Neighbouring pixels often share a bin, and a
    // chain of adds to one address waits on each store: pixel j of a block
    // adds to copy j % 4 of the votes, and the copies are summed after.
    std::fill(t.row_votes.begin(), t.row_votes.end(), 0.0f);
    const std::size_t plane = std::size_t(cols_) * 2 * kBins;
    for (int bx = 0; bx < cols_; bx++) {
      float* votes = t.row_votes.data() + std::size_t(bx) * 2 * kBins;
      const int x0 = bx * kStride;
      auto vote = [&](int j, int cell) {
        const std::size_t x = std::size_t(x0 + j);
        float* h = votes + std::size_t(j % kCopies) * plane + cell * kBins;
        const float wgt = aw.w[std::size_t(j)][std::size_t(cell)];
        h[t.bin[x]] += wgt * t.vote[x];
        h[t.upper_bin[x]] += wgt * t.upper_vote[x];
      };
      for (int j = 0; j < kCell / 2; j++) vote(j, 0);
      for (int j = kCell / 2; j < kBlock - kCell / 2; j++) {
        vote(j, 0);
        vote(j, 1);
      }
      for (int j = kBlock - kCell / 2; j < kBlock; j++) vote(j, 1);
    }
    for (int c = 1; c < kCopies; c++) addScaled(t.row_votes.data(), t.row_votes.data() + std::size_t(c) * plane, 1.0f, int(plane));
    // Down: this row into the cell rows of the (up to) two block rows it
    // lies in. Each cell row of a block row is a plane laid out as the
    // row's votes are, so adding them is one long contiguous loop.
    const int by = y / kStride, i = y % kStride;
    for (int k = 0; k < 2; k++) {
      const int block_row = by - k, offset = i + k * kStride;
      if (block_row < 0 || block_row >= rows_) continue;
      for (int cy = 0; cy < 2; cy++) {
        const float wgt = aw.w[std::size_t(offset)][std::size_t(cy)];
        if (wgt == 0) continue;
        addScaled(cellRowPlane(t, block_row, cy), t.row_votes.data(), wgt, int(plane));
      }
    }
  }
  // The planes into OpenCV's order within a block (cells column by column), normalised.
  for (int by = 0; by < rows_; by++)
    for (int bx = 0; bx < cols_; bx++) {
      float* dst = blocks_.data() + (std::size_t(by) * std::size_t(cols_) + std::size_t(bx)) * kBlockFloats;
      for (int cy = 0; cy < 2; cy++) {
        const float* src = cellRowPlane(t, by, cy) + std::size_t(bx) * 2 * kBins;
        for (int cx = 0; cx < 2; cx++) std::copy_n(src + cx * kBins, kBins, dst + cellOffset(cx, cy));
      }
      normaliseBlock(dst);
    }
}

float* HogBlockGrid::cellRowPlane(HogGridScratch& t, int block_row, int cy) const {
  return t.cell_rows.data() + (std::size_t(block_row) * 2 + std::size_t(cy)) * std::size_t(cols_) * 2 * kBins;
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
