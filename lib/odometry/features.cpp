#include "ppd/odometry/features.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>

namespace ppd::odo {

namespace {

// 16 sample offsets in an 11x11 window: a ring and a cross, so that both the
// neighbourhood's shape and its centre count.
constexpr int kPattern[16][2] = {{-5, -5}, {0, -5}, {5, -5}, {-3, -2}, {3, -2}, {-5, 0}, {-2, 0}, {2, 0},
                                 {5, 0},   {-3, 2}, {3, 2},  {-5, 5}, {0, 5},  {5, 5},  {0, -2}, {0, 2}};
constexpr int kBorder = 6;

inline int sad32(const uint8_t* a, const uint8_t* b) {
  int s = 0;
  for (int i = 0; i < 32; i++) s += std::abs(int(a[i]) - int(b[i]));
  return s;
}

}  // namespace

void FeatureExtractor::extract(const cv::Mat& gray, FeatureSet& out) {
  CV_Assert(gray.type() == CV_8UC1);
  out.image_size = gray.size();
  keypoints_.clear();
  cv::FAST(gray, keypoints_, p_.fast_threshold, true);

  // Bucketing: the strongest few per cell.
  const int bs = p_.bucket_size;
  const int bcols = (gray.cols + bs - 1) / bs, brows = (gray.rows + bs - 1) / bs;
  std::sort(keypoints_.begin(), keypoints_.end(),
            [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
  std::vector<int> count(std::size_t(bcols * brows), 0);

  // Gradients, stored as bytes centred on 128 (a quarter of the Sobel value).
  cv::Sobel(gray, dx_, CV_16S, 1, 0, 3);
  cv::Sobel(gray, dy_, CV_16S, 0, 1, 3);

  out.points.clear();
  out.descriptors.clear();
  out.responses.clear();
  for (const cv::KeyPoint& k : keypoints_) {
    const int x = int(k.pt.x + 0.5f), y = int(k.pt.y + 0.5f);
    if (x < kBorder || y < kBorder || x >= gray.cols - kBorder || y >= gray.rows - kBorder) continue;
    int& c = count[std::size_t((y / bs) * bcols + x / bs)];
    if (c >= p_.per_bucket) continue;
    c++;
    std::array<uint8_t, 32> d;
    for (int i = 0; i < 16; i++) {
      const int px = x + kPattern[i][0], py = y + kPattern[i][1];
      d[std::size_t(i)] = cv::saturate_cast<uint8_t>(dx_.at<int16_t>(py, px) / 4 + 128);
      d[std::size_t(16 + i)] = cv::saturate_cast<uint8_t>(dy_.at<int16_t>(py, px) / 4 + 128);
    }
    out.points.push_back(k.pt);
    out.descriptors.push_back(d);
    out.responses.push_back(k.response);
  }

  // Grid index for matching.
  out.cols = (gray.cols + out.cell - 1) / out.cell;
  out.rows = (gray.rows + out.cell - 1) / out.cell;
  const int cells = out.cols * out.rows;
  out.cell_start.assign(std::size_t(cells + 1), 0);
  std::vector<int> cell_of(out.points.size());
  for (std::size_t i = 0; i < out.points.size(); i++) {
    const int c = int(out.points[i].y) / out.cell * out.cols + int(out.points[i].x) / out.cell;
    cell_of[i] = c;
    out.cell_start[std::size_t(c + 1)]++;
  }
  for (int c = 0; c < cells; c++) out.cell_start[std::size_t(c + 1)] += out.cell_start[std::size_t(c)];
  out.order.assign(out.points.size(), 0);
  std::vector<int> fill(out.cell_start.begin(), out.cell_start.end() - 1);
  for (std::size_t i = 0; i < out.points.size(); i++) out.order[std::size_t(fill[std::size_t(cell_of[i])]++)] = int(i);
}

namespace {

// Best and second-best match of descriptor `d` at `pt` among `set`'s features
// within `radius`.
void bestTwo(const FeatureSet& set, const cv::Point2f& pt, const uint8_t* d, int radius, int& best,
             int& best_sad, int& second_sad) {
  best = -1;
  best_sad = second_sad = 1 << 30;
  const int c0 = std::max(0, int(pt.x - radius) / set.cell), c1 = std::min(set.cols - 1, int(pt.x + radius) / set.cell);
  const int r0 = std::max(0, int(pt.y - radius) / set.cell), r1 = std::min(set.rows - 1, int(pt.y + radius) / set.cell);
  const float r2 = float(radius) * float(radius);
  for (int r = r0; r <= r1; r++)
    for (int c = c0; c <= c1; c++) {
      const int cell = r * set.cols + c;
      for (int k = set.cell_start[std::size_t(cell)]; k < set.cell_start[std::size_t(cell + 1)]; k++) {
        const int j = set.order[std::size_t(k)];
        const cv::Point2f q = set.points[std::size_t(j)];
        const float dx = q.x - pt.x, dy = q.y - pt.y;
        if (dx * dx + dy * dy > r2) continue;
        const int s = sad32(d, set.descriptors[std::size_t(j)].data());
        if (s < best_sad) {
          second_sad = best_sad;
          best_sad = s;
          best = j;
        } else if (s < second_sad) {
          second_sad = s;
        }
      }
    }
}

}  // namespace

void matchFeatures(const FeatureSet& prev, const FeatureSet& cur, const FeatureParams& p, std::vector<Match>& out) {
  out.clear();
  if (prev.points.empty() || cur.points.empty()) return;
  for (std::size_t i = 0; i < cur.points.size(); i++) {
    int j, sad, second;
    bestTwo(prev, cur.points[i], cur.descriptors[i].data(), p.search_radius, j, sad, second);
    if (j < 0 || sad > p.max_sad || double(sad) > p.ratio * double(second)) continue;
    // Mutual: cur[i] must also be prev[j]'s best.
    int back, bsad, bsecond;
    bestTwo(cur, prev.points[std::size_t(j)], prev.descriptors[std::size_t(j)].data(), p.search_radius, back, bsad,
            bsecond);
    if (back != int(i)) continue;
    out.push_back({j, int(i)});
  }
}

}  // namespace ppd::odo
