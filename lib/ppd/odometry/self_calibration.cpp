#include "ppd/odometry/self_calibration.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::odo {

namespace {

constexpr double kHorizonBin = 0.5;   // px
constexpr double kHeightBin = 0.01;   // m
constexpr int kHeightBins = 400;      // up to 4 m

// The value below which `fraction` of a histogram's count lies, in bins (linear within a bin).
double histogramQuantile(const std::vector<int>& bins, long long total, double fraction) {
  const double target = fraction * double(total);
  double seen = 0;
  for (std::size_t i = 0; i < bins.size(); i++) {
    if (seen + bins[i] >= target && bins[i] > 0) return double(i) + (target - seen) / bins[i];
    seen += bins[i];
  }
  return double(bins.size());
}

// Weighted least squares y = p0 * u + p1 * v + p2 over the entries `use`.
bool fitPlane(const double* u, const double* v, const double* y, const double* w, const bool* use, int n,
              cv::Vec3d& p) {
  cv::Matx33d H = cv::Matx33d::zeros();
  cv::Vec3d g(0, 0, 0);
  int used = 0;
  for (int i = 0; i < n; i++) {
    if (!use[i]) continue;
    const cv::Vec3d j(u[i], v[i], 1);
    H += w[i] * (j * j.t());
    g += w[i] * y[i] * j;
    used++;
  }
  return used >= 5 && cv::solve(H, g, p, cv::DECOMP_CHOLESKY);
}

// Bins of half a pixel that start one image height above the picture's top.
void addRow(std::vector<int>& bins, int& count, double row, int image_height) {
  const double b = (row + image_height) / kHorizonBin;
  if (!(b >= 0 && b < double(bins.size()))) return;
  bins[std::size_t(b)]++;
  count++;
}

// Their median row, and its uncertainty: neighbouring frames' measures are
// not independent (the road's own slope, a second of swaying), so a tenth
// of them counts.
double medianRow(const std::vector<int>& bins, int count, int image_height, double& sigma) {
  const double q1 = histogramQuantile(bins, count, 0.25);
  const double q2 = histogramQuantile(bins, count, 0.5);
  const double q3 = histogramQuantile(bins, count, 0.75);
  const double spread = 0.74 * (q3 - q1) * kHorizonBin;
  sigma = std::max(1.0, spread / std::sqrt(std::max(1.0, count / 10.0)));
  return q2 * kHorizonBin - image_height;
}


}  // namespace

SelfCalibration::SelfCalibration(cv::Size image, const SelfCalibrationParams& params) : p_(params), image_(image) {
  reset();
}

void SelfCalibration::reset() {
  horizon_bins_.assign(std::size_t(std::ceil(3 * image_.height / kHorizonBin)) + 1, 0);
  horizon_count_ = 0;
  lane_horizon_bins_.assign(horizon_bins_.size(), 0);
  lane_horizon_count_ = 0;
  shear_normal_ = cv::Matx22d::zeros();
  shear_rhs_ = cv::Vec2d(0, 0);
  shear_cc_ = 0;
  shear_views_ = turning_views_ = 0;
  turned_ = 0;
  prev_view_.release();
  height_bins_.assign(kHeightBins, 0);
  lane_views_ = 0;
}


void SelfCalibration::addHorizon(double row) { addRow(horizon_bins_, horizon_count_, row, image_.height); }

void SelfCalibration::addLaneHorizon(double row) { addRow(lane_horizon_bins_, lane_horizon_count_, row, image_.height); }

double SelfCalibration::horizonRow(double* sigma, bool* from_lanes) const {
  // The lane lines' vanishing point where they were seen often enough; the
  // direction of travel otherwise (biased by a few pixels on rendered
  // drives: the 5-point translation's vertical component at 15 fps).
  double s = 0.25 * image_.height, row = 0.5 * image_.height;
  const bool lanes = lane_horizon_count_ >= p_.min_lane_views;
  if (lanes)
    row = medianRow(lane_horizon_bins_, lane_horizon_count_, image_.height, s);
  else if (horizon_count_ > 0)
    row = medianRow(horizon_bins_, horizon_count_, image_.height, s);
  if (sigma) *sigma = s;
  if (from_lanes) *from_lanes = lanes;
  return row;
}

void SelfCalibration::addRoadView(const cv::Mat& view, const RoadViewGeometry& g, double yaw) {
  if (view.empty() || view.type() != CV_8UC1 || !(g.lateral_step > 0) || !(g.forward_step > 0) || !(g.height > 0) ||
      !(g.focal > 0))
    return;
  // Views of about the same span of road compare (the shear fit's other
  // terms take one that starts a little farther or is a little larger).
  const bool comparable = !prev_view_.empty() && prev_view_.size() == view.size() &&
                          std::abs(g.nearest - prev_geometry_.nearest) < 1.0 &&
                          std::abs(g.focal / prev_geometry_.focal - 1) < 0.02 &&
                          std::abs(g.height / prev_geometry_.height - 1) < 0.02;
  if (comparable) measureShear(prev_view_, view, g, yaw);
  view.copyTo(prev_view_);
  prev_geometry_ = g;
  measureLaneWidth(view, g);
}


void SelfCalibration::measureShear(const cv::Mat& prev, const cv::Mat& cur, const RoadViewGeometry& g, double yaw) {
  // The near three quarters of the view (the far road is a few image rows
  // stretched over many, too blurred to register), in a grid of patches,
  // each registered against the last view's after the whole near road's
  // shift is taken out. Then the motion field's affine fit:
  //   dX = a Z + b + e X,  dZ = c X + d + h Z
  // (e and h take a bump's pitch, a wrong horizon's stretch); patches that
  // disagree with it (a car in one of them) are left out and it is fitted
  // again.
  constexpr int kCols = 4, kRows = 4, kPatches = kCols * kRows;
  const int pw = cur.cols / kCols, ph = (cur.rows * 5 / 8) / kRows, top = cur.rows - kRows * ph;
  cur.convertTo(cur_f_, CV_32F);
  prev.convertTo(prev_f_, CV_32F);
  const cv::Rect near(0, top, cur.cols, kRows * ph);
  if (whole_window_.size() != near.size()) cv::createHanningWindow(whole_window_, near.size(), CV_32F);
  if (window_.size() != cv::Size(pw, ph)) cv::createHanningWindow(window_, cv::Size(pw, ph), CV_32F);
  double response = 0;
  const cv::Point2d whole = cv::phaseCorrelate(prev_f_(near), cur_f_(near), whole_window_, &response);
  if (response < p_.min_view_response) return;
  const int sx = int(std::lround(whole.x)), sy = int(std::lround(whole.y));
  double X[kPatches], Z[kPatches], dX[kPatches], dZ[kPatches], w[kPatches];
  bool use[kPatches];
  int n = 0;
  for (int r = 0; r < kRows; r++)
    for (int c = 0; c < kCols; c++) {
      const cv::Rect at(c * pw, top + r * ph, pw, ph);
      const cv::Rect from = at - cv::Point(sx, sy);  // where its content was
      if ((from & cv::Rect(0, 0, cur.cols, cur.rows)) != from) continue;
      double q = 0;
      const cv::Point2d d = cv::phaseCorrelate(prev_f_(from), cur_f_(at), window_, &q);
      if (q < p_.min_patch_response) continue;
      X[n] = (at.x + 0.5 * pw - 0.5 * cur.cols) * g.lateral_step;
      Z[n] = g.nearest + (cur.rows - (at.y + 0.5 * ph)) * g.forward_step;
      dX[n] = (d.x + sx) * g.lateral_step;
      dZ[n] = -(d.y + sy) * g.forward_step;  // far rows are at the top
      w[n] = q;
      use[n] = true;
      n++;
    }
  if (n < 8) return;
  cv::Vec3d px, pz;
  for (int round = 0; round < 2; round++) {
    if (!fitPlane(Z, X, dX, w, use, n, px) || !fitPlane(X, Z, dZ, w, use, n, pz)) return;
    if (round == 1) break;
    // Out: patches more than 0.15 m (or three times the median) off.
    double err[kPatches], sorted[kPatches];
    for (int i = 0; i < n; i++)
      sorted[i] = err[i] = std::hypot(dX[i] - (px[0] * Z[i] + px[1] * X[i] + px[2]),
                                      dZ[i] - (pz[0] * X[i] + pz[1] * Z[i] + pz[2]));
    std::nth_element(sorted, sorted + n / 2, sorted + n);
    const double limit = std::max(0.15, 3 * sorted[n / 2]);
    int kept = 0;
    for (int i = 0; i < n; i++) kept += use[i] = err[i] < limit;
    if (kept < 8) return;
  }
  // A = a f and C = c / f make every view's shears comparable whatever
  // focal length it was built with; D, the forward step over f, is what a
  // bias of C (a roll, a road's camber) grows with on straight road too.
  const double a = px[0], c = pz[0];
  const double forward =
      -(pz[1] * (g.nearest + 0.3 * cur.rows * g.forward_step) + pz[2]) - (g.nearest - prev_geometry_.nearest);
  const cv::Vec2d j(a * g.focal, forward / g.focal);
  const double C = c / g.focal;
  shear_normal_ += j * j.t();
  shear_rhs_ += C * j;
  shear_cc_ += C * C;
  shear_views_++;
  if (std::abs(yaw) >= p_.min_turn) {
    turning_views_++;
    turned_ += std::abs(yaw);
  }
}

void SelfCalibration::measureLaneWidth(const cv::Mat& view, const RoadViewGeometry& g) {
  const double lateral_step = g.lateral_step, height = g.height;
  // Lane lines are bright ridges a few columns wide along the view, found in
  // its far and its near half apart.
  const int cols = view.cols, half = view.rows / 2, centre = cols / 2, off = std::max(2, int(0.2 / lateral_step));
  double left[2], right[2];
  for (int part = 0; part < 2; part++) {
    profile_.assign(std::size_t(cols), 0.f);
    valid_.assign(std::size_t(cols), 0);
    std::vector<float>& prof = profile_;
    std::vector<int>& valid = valid_;
    for (int r = part * half; r < (part + 1) * half; r++) {
      const uint8_t* row = view.ptr<uint8_t>(r);
      for (int j = off; j < cols - off; j++) {
        const int a = row[j - off], b = row[j], d = row[j + off];
        if (!a || !b || !d) continue;
        prof[std::size_t(j)] += float(std::max(0, std::min(b - a, b - d)));  // darker on both sides: no kerb
        valid[std::size_t(j)]++;
      }
    }
    std::vector<float>& sorted = sorted_;
    sorted.clear();
    for (int j = 0; j < cols; j++) {
      if (valid[std::size_t(j)] < half / 2) {
        prof[std::size_t(j)] = 0;
        continue;
      }
      prof[std::size_t(j)] /= float(valid[std::size_t(j)]);
      sorted.push_back(prof[std::size_t(j)]);
    }
    if (sorted.size() < std::size_t(cols / 2)) return;
    std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
    // Paint stands out of asphalt: a lane line's ridge is tens of times the
    // road's median (Udacity's freeway: 30-500 times); a kerb stone, a
    // shadow's edge or a manhole on a textured street is not (KITTI 06's
    // best: 8-13 times).
    const double floor_level = std::max(p_.min_line_contrast, p_.min_line_ratio * sorted[sorted.size() / 2]);
    // The strongest ridge on each side, 0.6-3 m from the camera's column.
    const auto peak = [&](int from, int to, double& at) {
      int best = -1;
      for (int j = std::max(from, 1); j <= std::min(to, cols - 2); j++)
        if (prof[std::size_t(j)] > floor_level && (best < 0 || prof[std::size_t(j)] > prof[std::size_t(best)]))
          best = j;
      if (best < 0) return false;
      const double l = prof[std::size_t(best - 1)], c = prof[std::size_t(best)], r = prof[std::size_t(best + 1)];
      const double den = l - 2 * c + r;
      at = best + (den < 0 ? 0.5 * (l - r) / den : 0.0);
      return true;
    };
    const int near = int(0.6 / lateral_step), far = int(3.0 / lateral_step);
    if (!peak(centre - far, centre - near, left[part]) || !peak(centre + near, centre + far, right[part])) return;
  }
  // Index 0 is the far half, 1 the near. Lines that bend alike are a curve
  // or a lane change; lines that spread alike (the far pair wider or
  // narrower than the near) are a horizon row off by delta: a row Z_a
  // metres ahead in the view is then (1 + delta Z_a / (f h)) too wide.
  const double mid_far = 0.5 * (left[0] + right[0]), mid_near = 0.5 * (left[1] + right[1]);
  if (std::abs(mid_far - mid_near) > 3) return;
  const double s_far = (right[0] - left[0]) * lateral_step, s_near = (right[1] - left[1]) * lateral_step;
  if (s_near < 2.0 || s_near > 6.0 || std::abs(s_far / s_near - 1) > 0.3) return;
  const double z_far = g.nearest + (view.rows - 0.5 * half) * g.forward_step;
  const double z_near = g.nearest + 0.5 * half * g.forward_step;
  const double ratio = s_far / s_near, F = g.focal * g.height;
  const double delta = F * (ratio - 1) / (z_far - ratio * z_near);
  // The width at the camera, where the horizon's error does not reach.
  const double spacing = s_near - (s_far - s_near) * z_near / (z_far - z_near);
  if (!(spacing > 1.5)) return;
  addLaneHorizon(g.horizon - delta);
  const double h = p_.lane_width * height / spacing;
  const double bin = h / kHeightBin;
  if (!(bin >= 0 && bin < kHeightBins)) return;
  height_bins_[std::size_t(bin)]++;
  lane_views_++;
}

CameraEstimate SelfCalibration::estimate() const {
  CameraEstimate e;
  e.steps = horizon_count_;
  e.turning_views = turning_views_;
  e.turned = turned_;
  e.lane_views = lane_views_;
  double horizon_sigma = 0;
  e.horizon_row = horizonRow(&horizon_sigma, &e.horizon_from_lanes);
  e.pitch_measured = horizon_count_ >= 10 || e.horizon_from_lanes;
  if (!e.pitch_measured) e.horizon_row = 0.5 * image_.height;

  // The focal length: C = -A / f^2 + b D over the views, fitted as 1/f^2
  // and b (A, the lateral shear, is the better measured), combined with the
  // prior in log focal length.
  const double w = image_.width;
  const double f_prior = 0.5 * w / std::tan(0.5 * p_.prior_hfov_deg * CV_PI / 180);
  double log_f = std::log(f_prior), log_sigma = p_.prior_focal_sigma;
  cv::Vec2d fit;
  if (turning_views_ >= p_.min_turning_views && shear_views_ > 2 &&
      cv::solve(shear_normal_, shear_rhs_, fit, cv::DECOMP_CHOLESKY) && fit[0] < 0) {
    const double inv_f2 = -fit[0];
    // The scatter of C about the fit gives the fit's uncertainty.
    const double rss = std::max(0.0, shear_cc_ - 2 * fit.dot(shear_rhs_) + fit.dot(shear_normal_ * fit));
    const double variance = rss / (shear_views_ - 2);
    const double sigma_inv_f2 = std::sqrt(variance * shear_normal_.inv()(0, 0));
    const double measured = -0.5 * std::log(inv_f2), measured_sigma = 0.5 * sigma_inv_f2 / inv_f2;
    const double wm = 1 / (measured_sigma * measured_sigma), wp = 1 / (log_sigma * log_sigma);
    log_f = (wm * measured + wp * log_f) / (wm + wp);
    log_sigma = 1 / std::sqrt(wm + wp);
  }
  const double f = std::exp(log_f);
  e.focal_sigma = log_sigma;
  e.focal_measured = log_sigma < p_.focal_measured_sigma;
  e.intrinsics.width = image_.width;
  e.intrinsics.height = image_.height;
  e.intrinsics.fx = e.intrinsics.fy = f;
  e.intrinsics.cx = 0.5 * image_.width;
  e.intrinsics.cy = 0.5 * image_.height;

  e.mount.pitch = std::atan2(e.intrinsics.cy - e.horizon_row, f);
  e.pitch_sigma = e.pitch_measured ? horizon_sigma / f : std::atan(0.25 * image_.height / f);

  // The height: the median of the lane views' heights, as uncertain as the
  // lane width is, and as they scatter.
  e.mount.height = p_.prior_height;
  e.height_sigma = p_.prior_height_sigma;
  if (lane_views_ >= p_.min_lane_views) {
    const double q1 = histogramQuantile(height_bins_, lane_views_, 0.25) * kHeightBin;
    const double q2 = histogramQuantile(height_bins_, lane_views_, 0.5) * kHeightBin;
    const double q3 = histogramQuantile(height_bins_, lane_views_, 0.75) * kHeightBin;
    const double scatter = 0.74 * (q3 - q1) / std::sqrt(std::max(1.0, lane_views_ / 10.0));
    const double width = q2 * p_.lane_width_sigma / p_.lane_width;
    e.mount.height = q2;
    e.height_sigma = std::hypot(width, scatter);
    e.height_measured = e.height_sigma < p_.prior_height_sigma;
    if (!e.height_measured) {
      e.mount.height = p_.prior_height;
      e.height_sigma = p_.prior_height_sigma;
    }
  }
  return e;
}

}  // namespace ppd::odo
