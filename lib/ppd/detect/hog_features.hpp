// HOG features of a whole image, every block computed once, and linear
// window models scored on them. cv::HOGDescriptor::detect recomputes its
// gradients and block cache on every call and compute() rebuilds its tables
// for every crop; here one image's blocks serve every window and every model
// that share the layout, and nothing is allocated per window.
//
// Only the layout every model of this project uses: 16x16 blocks of 8x8
// cells on an 8-pixel grid, 9 unsigned orientation bins, the Gaussian block
// weighting (sigma 4), trilinear voting and L2-Hys normalisation of
// cv::HOGDescriptor without gamma correction. The values match OpenCV's for
// that layout to float rounding (tests/lib/test_detect.cpp checks), so weights
// trained on OpenCV's descriptors score the same here.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::det {

// The working memory of computing a grid (a few MB for a wide strip): one
// per detector serves all the grids it fills, which keep only their blocks.
struct HogGridScratch {
  std::vector<float> cell_rows;        // the blocks while they are summed: [block row][cell y][block x][cell x][bin]
  std::vector<float> dx, dy, magnitude, angle;  // of the whole image
  std::vector<float> vote, upper_vote;          // of one row: the lower and upper bins' votes
  std::vector<int> bin, upper_bin;     // of one row: each pixel's two orientation bins
  std::vector<float> row_votes;        // one image row filtered across: [copy][block x][cell x][bin]
};

class HogBlockGrid {
 public:
  static constexpr int kCell = 8, kBlock = 16, kStride = 8, kBins = 9;
  static constexpr int kBlockFloats = 4 * kBins;  // 2x2 cells

  // Whether a cv::HOGDescriptor layout is the one this grid computes.
  static bool supports(cv::Size block, cv::Size block_stride, cv::Size cell, int bins);

  // The blocks of an 8-bit image, 1 or 3 channels (per pixel the channel of
  // the strongest gradient, as OpenCV does), its borders reflected.
  void compute(const cv::Mat& image) { compute(image, scratch_); }
  void compute(const cv::Mat& image, HogGridScratch& scratch);
  // Blocks across and down: (size - 16) / 8 + 1; block (bx, by) covers the
  // pixels from (8 bx, 8 by).
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  // The 36 values of a block, in cv::HOGDescriptor's order within a block.
  const float* block(int bx, int by) const {
    return blocks_.data() + (std::size_t(by) * std::size_t(cols_) + std::size_t(bx)) * kBlockFloats;
  }
  // The descriptor of a `window`-pixel window whose top-left block is
  // (bx, by), in cv::HOGDescriptor's order. Appends to `out`.
  void appendWindow(int bx, int by, cv::Size window, std::vector<float>& out) const;

 private:
  void gradientRow(const cv::Mat& image, int y, HogGridScratch& t) const;
  // The votes of cell row `cy` (0, 1) of a row of blocks, [block x][cell x][bin].
  float* cellRowPlane(HogGridScratch& t, int block_row, int cy) const;
  int cols_ = 0, rows_ = 0;
  std::vector<float> blocks_;  // row-major grid of blocks
  HogGridScratch scratch_;     // for compute(image)
};

// A linear model of a `window`-pixel window (cv::HOGDescriptor order, bias
// last) with its weights laid out along the grid's rows: a window's margin is
// then one contiguous dot product per row of blocks.
class HogWindowScorer {
 public:
  HogWindowScorer() = default;
  HogWindowScorer(const std::vector<float>& weights, cv::Size window);
  // Blocks across and down of a window.
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  // w . x + b of the window whose top-left block is (bx, by).
  float margin(const HogBlockGrid& grid, int bx, int by) const;

 private:
  int cols_ = 0, rows_ = 0;
  std::vector<float> weights_;  // [block row][block column][36]
  float bias_ = 0;
};

}  // namespace ppd::det
