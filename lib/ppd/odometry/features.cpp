#include "ppd/odometry/features.hpp"

#include <opencv2/core/hal/intrin.hpp>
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
#if CV_SIMD128
  // Two 16-byte sums of absolute differences (psadbw on x86): the matcher
  // compares each feature with a couple of hundred, 3.6 ms of a 720p frame
  // byte by byte.
  return int(cv::v_reduce_sad(cv::v_load(a), cv::v_load(b)) + cv::v_reduce_sad(cv::v_load(a + 16), cv::v_load(b + 16)));
#else
  int s = 0;
  for (int i = 0; i < 32; i++) s += std::abs(int(a[i]) - int(b[i]));
  return s;
#endif
}

// The 3x3 Sobel derivatives at one pixel, as cv::Sobel(CV_16S, ksize 3) gives
// them: the descriptor needs them at 16 points a feature, not over the frame.
inline void sobelAt(const cv::Mat& g, int x, int y, int& dx, int& dy) {
  const uint8_t* a = g.ptr<uint8_t>(y - 1) + x;
  const uint8_t* b = g.ptr<uint8_t>(y) + x;
  const uint8_t* c = g.ptr<uint8_t>(y + 1) + x;
  dx = (a[1] - a[-1]) + 2 * (b[1] - b[-1]) + (c[1] - c[-1]);
  dy = (c[-1] + 2 * c[0] + c[1]) - (a[-1] + 2 * a[0] + a[1]);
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
  std::vector<int>& count = bucket_count_;
  count.assign(std::size_t(bcols * brows), 0);

  out.points.clear();
  out.descriptors.clear();
  out.responses.clear();
  for (const cv::KeyPoint& k : keypoints_) {
    const int x = int(k.pt.x + 0.5f), y = int(k.pt.y + 0.5f);
    if (x < kBorder || y < kBorder || x >= gray.cols - kBorder || y >= gray.rows - kBorder) continue;
    int& c = count[std::size_t((y / bs) * bcols + x / bs)];
    if (c >= p_.per_bucket) continue;
    c++;
    // Gradients, stored as bytes centred on 128 (a quarter of the Sobel value).
    std::array<uint8_t, 32> d;
    for (int i = 0; i < 16; i++) {
      int gx, gy;
      sobelAt(gray, x + kPattern[i][0], y + kPattern[i][1], gx, gy);
      d[std::size_t(i)] = cv::saturate_cast<uint8_t>(gx / 4 + 128);
      d[std::size_t(16 + i)] = cv::saturate_cast<uint8_t>(gy / 4 + 128);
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
  const std::size_t n = out.points.size();
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; i++) {
    const int c = int(out.points[i].y) / out.cell * out.cols + int(out.points[i].x) / out.cell;
    cell_of_[i] = c;
    out.cell_start[std::size_t(c + 1)]++;
  }
  for (int c = 0; c < cells; c++) out.cell_start[std::size_t(c + 1)] += out.cell_start[std::size_t(c)];
  out.order.resize(n);
  out.cell_points.resize(n);
  out.cell_descriptors.resize(n);
  fill_.assign(out.cell_start.begin(), out.cell_start.end() - 1);
  for (std::size_t i = 0; i < n; i++) {
    const std::size_t k = std::size_t(fill_[std::size_t(cell_of_[i])]++);
    out.order[k] = int(i);
    out.cell_points[k] = out.points[i];
    out.cell_descriptors[k] = out.descriptors[i];
  }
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
        const cv::Point2f q = set.cell_points[std::size_t(k)];
        const float dx = q.x - pt.x, dy = q.y - pt.y;
        if (dx * dx + dy * dy > r2) continue;
        const int s = sad32(d, set.cell_descriptors[std::size_t(k)].data());
        if (s < best_sad) {
          second_sad = best_sad;
          best_sad = s;
          best = set.order[std::size_t(k)];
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
