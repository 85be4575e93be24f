#include "ppd/track/flatness.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace ppd::track {
namespace {

// Ego frame -> drive frame on the road (X, Z), as EgoPose::toWorld.
cv::Matx33d egoToWorld(const EgoPose& e) {
  const double c = std::cos(e.yaw), s = std::sin(e.yaw);
  return {c, s, e.x, -s, c, e.z, 0, 0, 1};
}

cv::Point2d apply(const cv::Matx33d& h, const cv::Point2d& p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1);
  return {q[0] / q[2], q[1] / q[2]};
}

// Bilinear grey value at (x, y) in crop coordinates (a crop of at least
// 2 x 2); false outside.
bool sample(const cv::Mat& img, double x, double y, float& out) {
  if (!(x >= 0 && y >= 0 && x <= img.cols - 1 && y <= img.rows - 1)) return false;
  const int x0 = std::min(int(x), img.cols - 2), y0 = std::min(int(y), img.rows - 2);
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0);
  const uchar* r1 = img.ptr<uchar>(y0 + 1);
  out = float((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
  return true;
}

constexpr int kMaxSamples = 32;
using Grid = std::array<float, kMaxSamples * kMaxSamples>;
using Valid = std::array<bool, kMaxSamples * kMaxSamples>;

// Zero-mean normalised cross-correlation of a and b where both are valid;
// nothing when too few are.
std::optional<double> ncc(const Grid& a, const Grid& b, const Valid& valid, int n, double min_valid) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int count = 0;
  for (int i = 0; i < n; i++) {
    if (!valid[i]) continue;
    sa += a[i];
    sb += b[i];
    saa += double(a[i]) * a[i];
    sbb += double(b[i]) * b[i];
    sab += double(a[i]) * b[i];
    count++;
  }
  if (count < min_valid * n || count < 2) return std::nullopt;
  const double va = saa - sa * sa / count, vb = sbb - sb * sb / count;
  if (!(va > 0 && vb > 0)) return std::nullopt;
  return (sab - sa * sb / count) / std::sqrt(va * vb);
}

}  // namespace

std::optional<cv::Matx33d> roadMotion(const GroundPlane& previous_road, const EgoPose& previous,
                                      const GroundPlane& road, const EgoPose& current) {
  // Current pixel -> current ego frame -> drive frame -> previous ego frame -> previous pixel.
  const cv::Matx33d world_to_previous = egoToWorld(previous).inv();
  const cv::Matx33d h = previous_road.groundToImageMatrix() * world_to_previous * egoToWorld(current) *
                        road.imageToGroundMatrix();
  if (!(std::abs(cv::determinant(h)) > 1e-12) || !std::isfinite(h(2, 2))) return std::nullopt;
  return h;
}

Flatness judgeFlatness(const GreyCrop& previous, const cv::Rect2f& previous_box, const GreyCrop& current,
                       const cv::Rect2f& box, const cv::Matx33d& road_motion, const GroundPlane& road,
                       const FlatnessParams& p, FlatnessScores* scores) {
  FlatnessScores local;
  FlatnessScores& out = scores ? *scores : local;
  out = FlatnessScores();
  if (box.width < 4 || box.height < 4 || previous_box.width < 4 || previous_box.height < 4 ||
      previous.pixels.cols < 2 || previous.pixels.rows < 2 || current.pixels.cols < 2 || current.pixels.rows < 2)
    return Flatness::Unknown;
  // No road at or above the horizon: a box reaching up there stands.
  // (Unknown rather than Upright: an uncalibrated horizon may be off.)
  const double horizon = std::max(road.horizonRow(box.x), road.horizonRow(box.x + box.width));
  if (!(box.y > horizon + 2)) return Flatness::Unknown;
  // Standing on the road, a thing as tall as the camera is high reaches the
  // horizon (its box's height over its foot's depth below the horizon is
  // its height over the camera's). Only a box too short for a car is judged:
  // near the horizon the road's own pixels barely move, and a car there that
  // keeps its distance matches the road's prediction as well as any (seed
  // 2's rendered car 25 m ahead, its box's top on the horizon, was judged
  // flat). KITTI 00's window on the asphalt reads 0.63 camera heights.
  const double below = box.y + box.height - horizon;
  if (!(box.height < p.max_height * below)) return Flatness::Unknown;

  const int k = std::clamp(p.samples, 4, kMaxSamples);
  const int n = k * k;
  // The upright object's motion: a scaling about the foot of its box by
  // what the road does under the foot.
  const cv::Point2d foot_l(box.x, box.y + box.height), foot_r(box.x + box.width, box.y + box.height);
  const cv::Point2d was_l = apply(road_motion, foot_l), was_r = apply(road_motion, foot_r);
  const double scale = cv::norm(was_r - was_l) / box.width;
  const cv::Point2d foot = 0.5 * (foot_l + foot_r), was_foot = 0.5 * (was_l + was_r);
  if (!(scale > 0.2 && scale < 5) || !std::isfinite(was_foot.x) || !std::isfinite(was_foot.y))
    return Flatness::Unknown;

  Grid now, by_road, upright, moved;
  Valid valid;
  double parallax_upright = 0, parallax_moved = 0;
  const cv::Point2d prev_origin(previous.origin), cur_origin(current.origin);
  for (int j = 0; j < k; j++)
    for (int i = 0; i < k; i++) {
      const int s = j * k + i;
      const cv::Point2d q(box.x + (i + 0.5) * box.width / k, box.y + (j + 0.5) * box.height / k);
      const cv::Point2d a = apply(road_motion, q);
      const cv::Point2d b = was_foot + scale * (q - foot);
      const cv::Point2d c(previous_box.x + (q.x - box.x) * previous_box.width / box.width,
                          previous_box.y + (q.y - box.y) * previous_box.height / box.height);
      parallax_upright += cv::norm(a - b);
      parallax_moved += cv::norm(a - c);
      const cv::Point2d qc = q - cur_origin, ac = a - prev_origin, bc = b - prev_origin, cc = c - prev_origin;
      valid[s] = sample(current.pixels, qc.x, qc.y, now[s]) && sample(previous.pixels, ac.x, ac.y, by_road[s]) &&
                 sample(previous.pixels, bc.x, bc.y, upright[s]) && sample(previous.pixels, cc.x, cc.y, moved[s]);
    }
  out.parallax_upright = parallax_upright / n;
  out.parallax_moved = parallax_moved / n;
  if (parallax_upright / n < p.min_parallax || parallax_moved / n < p.min_parallax) return Flatness::Unknown;

  // Texture enough to tell anything.
  double sum = 0, sum2 = 0;
  int count = 0;
  for (int s = 0; s < n; s++)
    if (valid[s]) {
      sum += now[s];
      sum2 += double(now[s]) * now[s];
      count++;
    }
  if (count < p.min_valid * n) return Flatness::Unknown;
  const double mean = sum / count;
  if (!(std::sqrt(std::max(0.0, sum2 / count - mean * mean)) >= p.min_contrast)) return Flatness::Unknown;

  const auto r = ncc(now, by_road, valid, n, p.min_valid);
  const auto u = ncc(now, upright, valid, n, p.min_valid);
  const auto m = ncc(now, moved, valid, n, p.min_valid);
  out.road = r.value_or(NAN);
  out.upright = u.value_or(NAN);
  out.moved = m.value_or(NAN);
  if (!r || !u || !m) return Flatness::Unknown;
  const double other = std::max(*u, *m);
  if (*r >= p.min_match && *r >= other + p.margin) return Flatness::Flat;
  if (other >= p.min_match && other >= *r + p.margin) return Flatness::Upright;
  return Flatness::Unknown;
}

}  // namespace ppd::track
