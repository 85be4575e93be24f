#include "ppd/odometry/planar.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::odo {

cv::Matx33d PlanarMotion::rotation() const {
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
  const cv::Matx33d ry(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
  const cv::Matx33d rx(1, 0, 0, 0, cp, -sp, 0, sp, cp);
  return ry * rx;
}

cv::Vec3d PlanarMotion::direction() const { return {std::sin(heading), 0.0, std::cos(heading)}; }

cv::Matx33d PlanarMotion::essential() const {
  const cv::Vec3d t = direction();
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  return tx * rotation();
}

namespace {

// The three epipolar residuals x2' E x1 at motion (θ, ε, φ).
cv::Vec3d residuals(const cv::Point2d x1[3], const cv::Point2d x2[3], const PlanarMotion& m) {
  const cv::Matx33d E = m.essential();
  cv::Vec3d r;
  for (int i = 0; i < 3; i++) {
    const cv::Vec3d a(x1[i].x, x1[i].y, 1.0), b(x2[i].x, x2[i].y, 1.0);
    r[i] = b.dot(E * a);
  }
  return r;
}

}  // namespace

bool solvePlanarThreePoint(const cv::Point2d x1[3], const cv::Point2d x2[3], PlanarMotion& out,
                           const PlanarMotion& start) {
  PlanarMotion m = start;
  constexpr double kStep = 1e-7;
  for (int it = 0; it < 30; it++) {
    const cv::Vec3d r = residuals(x1, x2, m);
    // Jacobian by central differences: three parameters, cheap and exact enough.
    cv::Matx33d J;
    for (int k = 0; k < 3; k++) {
      PlanarMotion a = m, b = m;
      double* pa = k == 0 ? &a.yaw : k == 1 ? &a.pitch : &a.heading;
      double* pb = k == 0 ? &b.yaw : k == 1 ? &b.pitch : &b.heading;
      *pa += kStep;
      *pb -= kStep;
      const cv::Vec3d d = (residuals(x1, x2, a) - residuals(x1, x2, b)) * (0.5 / kStep);
      for (int i = 0; i < 3; i++) J(i, k) = d[i];
    }
    cv::Vec3d delta;
    if (!cv::solve(J, -r, delta, cv::DECOMP_LU)) return false;
    // Keep steps small: the model is only locally unique (φ and φ + π).
    const double len = cv::norm(delta);
    if (len > 0.5) delta *= 0.5 / len;
    m.yaw += delta[0];
    m.pitch += delta[1];
    m.heading += delta[2];
    if (len < 1e-13) break;
  }
  const cv::Vec3d r = residuals(x1, x2, m);
  if (!(cv::norm(r) < 1e-9) || !std::isfinite(m.yaw + m.pitch + m.heading)) return false;
  // The constraint cannot tell t from -t: return the representative with
  // positive z. The sign of the motion is decided later, by cheirality.
  m.heading = std::remainder(m.heading, 2 * M_PI);
  if (std::cos(m.heading) < 0) m.heading = std::remainder(m.heading + M_PI, 2 * M_PI);
  out = m;
  return true;
}

double signedSampsonDistance(const cv::Matx33d& E, const cv::Point2d& x1, const cv::Point2d& x2) {
  const cv::Vec3d a(x1.x, x1.y, 1.0), b(x2.x, x2.y, 1.0);
  const cv::Vec3d Ea = E * a, Etb = E.t() * b;
  const double den = Ea[0] * Ea[0] + Ea[1] * Ea[1] + Etb[0] * Etb[0] + Etb[1] * Etb[1];
  return den > 0 ? b.dot(Ea) / std::sqrt(den) : 0.0;
}

double sampsonDistanceSquared(const cv::Matx33d& E, const cv::Point2d& p1, const cv::Point2d& p2) {
  const double d = signedSampsonDistance(E, p1, p2);
  return d * d;
}

PlanarMotion refinePlanar(const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                          const std::vector<uint8_t>& use, const PlanarMotion& start, int iterations) {
  PlanarMotion m = start;
  constexpr double kStep = 1e-7;
  for (int it = 0; it < iterations; it++) {
    cv::Matx33d JtJ = cv::Matx33d::zeros();
    cv::Vec3d Jtr(0, 0, 0);
    // The essential matrices of the motion and of its central differences,
    // once an iteration rather than once a point.
    cv::Matx33d E[3][2];
    for (int k = 0; k < 3; k++)
      for (int side = 0; side < 2; side++) {
        PlanarMotion q = m;
        double* p = k == 0 ? &q.yaw : k == 1 ? &q.pitch : &q.heading;
        *p += side == 0 ? kStep : -kStep;
        E[k][side] = q.essential();
      }
    const cv::Matx33d E0 = m.essential();
    for (std::size_t i = 0; i < x1.size(); i++) {
      if (!use[i]) continue;
      const double r = signedSampsonDistance(E0, x1[i], x2[i]);
      cv::Vec3d J;
      for (int k = 0; k < 3; k++)
        J[k] = (signedSampsonDistance(E[k][0], x1[i], x2[i]) - signedSampsonDistance(E[k][1], x1[i], x2[i])) *
               (0.5 / kStep);
      JtJ += J * J.t();
      Jtr += J * r;
    }
    cv::Vec3d delta;
    if (!cv::solve(JtJ, -Jtr, delta, cv::DECOMP_CHOLESKY)) break;
    m.yaw += delta[0];
    m.pitch += delta[1];
    m.heading += delta[2];
    if (cv::norm(delta) < 1e-10) break;
  }
  return m;
}

int poseFromEssential(const cv::Matx33d& E, const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                      double max_depth, cv::Matx33d& R, cv::Vec3d& t) {
  cv::Mat R1m, R2m, tm;
  cv::decomposeEssentialMat(cv::Mat(E), R1m, R2m, tm);
  const cv::Matx33d Rs[2] = {cv::Matx33d(R1m), cv::Matx33d(R2m)};
  const cv::Vec3d t0(tm);
  const std::size_t n = std::min(x1.size(), x2.size());
  // good[r][s]: rotation r with +t (s = 0) or -t (s = 1). Flipping t flips
  // both depths of every point, so two passes count all four.
  int good[2][2] = {{0, 0}, {0, 0}};
  for (int r = 0; r < 2; r++) {
    const cv::Matx33d& Rr = Rs[r];
    for (std::size_t i = 0; i < n; i++) {
      // z1 a + t = z2 b in the second camera, a = R x1, b = x2 (z = 1 rays):
      // the depths (z1, z2) of the rays' closest approach.
      const cv::Vec3d a = Rr * cv::Vec3d(x1[i].x, x1[i].y, 1.0), b(x2[i].x, x2[i].y, 1.0);
      const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b), at = a.dot(t0), bt = b.dot(t0);
      const double det = aa * bb - ab * ab;
      if (!(det > 1e-15 * aa * bb)) continue;  // parallel rays: no depth
      const double z1 = (ab * bt - bb * at) / det, z2 = (aa * bt - ab * at) / det;
      if (z1 > 0 && z2 > 0 && z1 < max_depth && z2 < max_depth) good[r][0]++;
      else if (z1 < 0 && z2 < 0 && -z1 < max_depth && -z2 < max_depth) good[r][1]++;
    }
  }
  // recoverPose's order when counts tie: (R1, t), (R2, t), (R1, -t), (R2, -t).
  int best_r = 0, best_s = 0;
  for (int s = 0; s < 2; s++)
    for (int r = 0; r < 2; r++)
      if (good[r][s] > good[best_r][best_s]) {
        best_r = r;
        best_s = s;
      }
  R = Rs[best_r];
  t = best_s == 0 ? t0 : -t0;
  return good[best_r][best_s];
}

RansacResult ransacPlanar(const std::vector<cv::Point2d>& x1, const std::vector<cv::Point2d>& x2,
                          const RansacParams& params) {
  RansacResult best;
  const int n = int(std::min(x1.size(), x2.size()));
  if (n < 3) return best;
  cv::RNG rng(params.seed);
  const double thr2 = params.threshold * params.threshold;
  std::vector<uint8_t> mask(std::size_t(n), 0);
  best.inliers.assign(std::size_t(n), 0);
  int needed = params.max_iterations;
  int it = 0;
  for (; it < needed && it < params.max_iterations; it++) {
    int idx[3];
    idx[0] = rng.uniform(0, n);
    do idx[1] = rng.uniform(0, n); while (idx[1] == idx[0]);
    do idx[2] = rng.uniform(0, n); while (idx[2] == idx[0] || idx[2] == idx[1]);
    const cv::Point2d a[3] = {x1[std::size_t(idx[0])], x1[std::size_t(idx[1])], x1[std::size_t(idx[2])]};
    const cv::Point2d b[3] = {x2[std::size_t(idx[0])], x2[std::size_t(idx[1])], x2[std::size_t(idx[2])]};
    PlanarMotion m;
    if (!solvePlanarThreePoint(a, b, m)) continue;
    const cv::Matx33d E = m.essential();
    int count = 0;
    for (int i = 0; i < n; i++) {
      const bool in = sampsonDistanceSquared(E, x1[std::size_t(i)], x2[std::size_t(i)]) < thr2;
      mask[std::size_t(i)] = in;
      count += in;
    }
    if (count > best.inlier_count) {
      best.inlier_count = count;
      best.motion = m;
      best.inliers.swap(mask);
      mask.assign(std::size_t(n), 0);
      best.ok = true;
      // Adaptive: enough draws to see an all-inlier triple with the confidence asked.
      const double w = double(count) / n;
      const double p_all = w * w * w;
      if (p_all >= 1.0 - 1e-12) needed = params.min_iterations;
      else if (p_all > 0)
        needed = std::max(params.min_iterations,
                          int(std::ceil(std::log(1 - params.confidence) / std::log(1 - p_all))));
    }
  }
  best.iterations = it;
  return best;
}

}  // namespace ppd::odo
