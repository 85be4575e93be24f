// Features for visual odometry: FAST corners with non-maximum suppression,
// bucketed so that they spread over the image, each described by the signs
// and sizes of the image gradient around it (32 bytes, compared by SAD, which
// ignores brightness offsets), matched between frames with a ratio test and
// a mutual check.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace ppd::odo {

struct FeatureParams {
  int fast_threshold = 15;
  int bucket_size = 32;          // px
  int per_bucket = 4;            // strongest features kept per bucket
  int search_radius = 140;       // px, how far a feature may move between frames
  double ratio = 0.85;           // best / second-best SAD
  int max_sad = 32 * 40;         // reject matches worse than this
};

struct FeatureSet {
  std::vector<cv::Point2f> points;
  std::vector<std::array<uint8_t, 32>> descriptors;
  std::vector<float> responses;
  cv::Size image_size;
  // Points by grid cell, for matching: cell_start[c] .. cell_start[c+1]
  // index `order` (the feature's index) and copies of its point and
  // descriptor in that order, so that a search reads memory in sequence.
  int cell = 32, cols = 0, rows = 0;
  std::vector<int> cell_start, order;
  std::vector<cv::Point2f> cell_points;
  std::vector<std::array<uint8_t, 32>> cell_descriptors;
};

class FeatureExtractor {
 public:
  explicit FeatureExtractor(const FeatureParams& p = FeatureParams()) : p_(p) {}
  // `gray` is an 8-bit image (the luma plane). Reuses its buffers between calls.
  void extract(const cv::Mat& gray, FeatureSet& out);
  const FeatureParams& params() const { return p_; }

 private:
  FeatureParams p_;
  std::vector<cv::KeyPoint> keypoints_;
  std::vector<int> cell_of_, fill_, bucket_count_;
};

struct Match {
  int prev, cur;
};

// Matches of `cur`'s features to `prev`'s (mutual best, ratio-tested).
void matchFeatures(const FeatureSet& prev, const FeatureSet& cur, const FeatureParams& p,
                   std::vector<Match>& out);

}  // namespace ppd::odo
