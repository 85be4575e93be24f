#include "ppd/odometry/static_mask.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::odo {

void StaticRegionMask::reset() {
  cols_ = rows_ = static_count_ = 0;
  seen_.clear();
  still_.clear();
  static_.clear();
}

bool StaticRegionMask::update(cv::Size size, const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur) {
  const int cols = (size.width + p_.cell - 1) / p_.cell, rows = (size.height + p_.cell - 1) / p_.cell;
  if (cols != cols_ || rows != rows_) {
    cols_ = cols;
    rows_ = rows;
    seen_.assign(std::size_t(cols * rows), 0.f);
    still_.assign(std::size_t(cols * rows), 0.f);
    static_.assign(std::size_t(cols * rows), 0);
    static_count_ = 0;
  }
  const std::size_t n = std::min(prev.size(), cur.size());
  if (n < 20) return false;
  flow_.resize(n);
  for (std::size_t i = 0; i < n; i++) flow_[i] = float(std::hypot(cur[i].x - prev[i].x, cur[i].y - prev[i].y));
  // The scene moves when a good part of the matches does; the static part
  // itself may be a large share of them (a bonnet under a smooth road).
  const std::size_t k = n * 8 / 10;
  std::nth_element(flow_.begin(), flow_.begin() + long(k), flow_.end());
  if (flow_[k] < p_.moving_flow_px) return false;
  for (std::size_t i = 0; i < n; i++) flow_[i] = float(std::hypot(cur[i].x - prev[i].x, cur[i].y - prev[i].y));

  const float keep = float(std::exp(-1.0 / p_.memory_frames));
  for (std::size_t c = 0; c < seen_.size(); c++) {
    seen_[c] *= keep;
    still_[c] *= keep;
  }
  for (std::size_t i = 0; i < n; i++) {
    const int c = cellOf(cur[i]);
    if (c < 0) continue;
    seen_[std::size_t(c)] += 1.f;
    if (flow_[i] < p_.still_flow_px) still_[std::size_t(c)] += 1.f;
  }
  static_count_ = 0;
  for (std::size_t c = 0; c < seen_.size(); c++) {
    // Judged once a cell has enough matches; kept as it was meanwhile.
    if (seen_[c] >= p_.min_observations) static_[c] = still_[c] >= p_.still_fraction * seen_[c];
    static_count_ += static_[c];
  }
  return true;
}

cv::Mat StaticRegionMask::cells() const {
  cv::Mat m(rows_, cols_, CV_8UC1);
  for (int y = 0; y < rows_; y++)
    for (int x = 0; x < cols_; x++) m.at<uint8_t>(y, x) = static_[std::size_t(y * cols_ + x)] ? 255 : 0;
  return m;
}

void FixedBottomEdge::reset() {
  frames_ = 0;
  lowest_row_ = 0;
  size_ = cv::Size();
}

void FixedBottomEdge::update(const cv::Mat& gray) {
  if (gray.size() != size_) {
    reset();
    size_ = gray.size();
  }
  lowest_row_ = gray.rows - 1;
  const int band_top = int(gray.rows * (1 - kBand)) / kScale;
  cv::resize(gray, small_, cv::Size(gray.cols / kScale, gray.rows / kScale), 0, 0, cv::INTER_AREA);
  const cv::Mat band = small_.rowRange(band_top, small_.rows);
  cv::Sobel(band, dx_, CV_32F, 1, 0, 3);
  cv::Sobel(band, dy_, CV_32F, 0, 1, 3);
  // Only near-horizontal edges count (a lane line at the bottom of the
  // picture is steep, and it too stays in place); each pixel votes the sign
  // of a clear one. A fixed edge votes the same way in nearly every frame; a
  // stain or a dash passes in a few, with both signs.
  for (int y = 0; y < dy_.rows; y++) {
    float* v = dy_.ptr<float>(y);
    const float* h = dx_.ptr<float>(y);
    for (int x = 0; x < dy_.cols; x++)
      v[x] = std::abs(v[x]) < 2 * std::abs(h[x]) || std::abs(v[x]) < kEdge ? 0.f : (v[x] > 0 ? 1.f : -1.f);
  }
  if (frames_ == 0) mean_ = cv::Mat::zeros(dy_.size(), CV_32F);
  frames_++;
  cv::accumulateWeighted(dy_, mean_, 1.0 / std::min(frames_, 100));
  if (frames_ < kMinFrames) return;
  // Per column, the highest row whose edge kept its sign and strength.
  column_rows_.clear();
  const int x0 = mean_.cols / 5, x1 = mean_.cols - mean_.cols / 5;
  for (int x = x0; x < x1; x++) {
    int top = mean_.rows;
    for (int y = 0; y < mean_.rows; y++) {
      if (std::abs(mean_.at<float>(y, x)) > kPersistence) {
        top = y;
        break;
      }
    }
    column_rows_.push_back(top);
  }
  // A bonnet spans the picture: most columns must agree. Edges parallel to
  // the road stay in place too (a barrier's top, a verge), but they stand
  // at the sides and low in slope: a minority of columns.
  std::sort(column_rows_.begin(), column_rows_.end());
  const int row = column_rows_[column_rows_.size() * 4 / 10];
  if (row < mean_.rows) lowest_row_ = std::max(0, (band_top + row) * kScale - 2 * kScale);
}

}  // namespace ppd::odo
