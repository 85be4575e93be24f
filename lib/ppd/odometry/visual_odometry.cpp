#include "ppd/odometry/visual_odometry.hpp"

#include "ppd/profile.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::odo {

VisualOdometry::VisualOdometry(const OdometryParams& params)
    : p_(params),
      extractor_(params.features),
      self_calibration_(cv::Size(params.intrinsics.width, params.intrinsics.height), params.self_calibration),
      initial_(params) {
  reset();
}

void VisualOdometry::reset() {
  p_.intrinsics = initial_.intrinsics;
  p_.mount = initial_.mount;
  self_calibration_.reset();
  pose_ = cv::Matx34d(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0);
  have_prev_ = false;
  static_mask_.reset();
  bottom_edge_.reset();
  last_speed_ = 0;
  frames_ = 0;
  road_pitch_ = p_.mount.pitch;
  road_pitch_weight_ = p_.mount_pitch_weight;
  pitch_from_lanes_ = false;
  settle_steps_ = 0;
  settle_ref_pitch_ = road_pitch_;
  road_pitch_settled_ = false;
}

double VisualOdometry::groundHeight(const cv::Matx33d& R, const cv::Vec3d& t, int& count, double half_width) {
  // Triangulate the inliers that should lie on the road (below the horizon,
  // in the middle of the image) with a unit baseline, and take the mode of
  // their heights below the camera by kernel density estimation.
  const Intrinsics& k = p_.intrinsics;
  const cv::Matx34d P1(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0);
  const cv::Matx34d P2(R(0, 0), R(0, 1), R(0, 2), t[0], R(1, 0), R(1, 1), R(1, 2), t[1], R(2, 0), R(2, 1),
                       R(2, 2), t[2]);
  const double sp = std::sin(road_pitch_), cp = std::cos(road_pitch_);
  const double horizon = k.cy - k.fy * std::tan(road_pitch_);
  const double lowest_row = lowestRoadRow();
  std::vector<double> heights;
  std::vector<cv::Vec3d> points;
  road_.clear();
  for (std::size_t i = 0; i < p1_.size(); i++) {
    const cv::Point2f& a = p1_[i];
    if (a.y < horizon + 0.15 * k.height || a.y > lowest_row) continue;
    // The ego's lane only: were the point on the road, it would be this far
    // to the side (from the row and the known height). Sidewalks and verges
    // beside the road often stand a kerb higher or lower.
    const double lateral = (a.x - k.cx) / k.fx * p_.mount.height / ((a.y - horizon) / k.fy);
    if (std::abs(lateral) > half_width) continue;
    // Linear triangulation of one point (normalised coordinates).
    const cv::Vec3d x1(n1_[i].x, n1_[i].y, 1), x2(n2_[i].x, n2_[i].y, 1);
    cv::Matx44d A;
    for (int c = 0; c < 4; c++) {
      A(0, c) = x1[0] * P1(2, c) - P1(0, c);
      A(1, c) = x1[1] * P1(2, c) - P1(1, c);
      A(2, c) = x2[0] * P2(2, c) - P2(0, c);
      A(3, c) = x2[1] * P2(2, c) - P2(1, c);
    }
    cv::Matx44d U, Vt;
    cv::Matx41d w;
    cv::SVD::compute(A, w, U, Vt, cv::SVD::MODIFY_A);
    const double W = Vt(3, 3);
    if (std::abs(W) < 1e-12) continue;
    const cv::Vec3d X(Vt(3, 0) / W, Vt(3, 1) / W, Vt(3, 2) / W);
    if (X[2] <= 0) continue;
    const double h = X[1] * cp + X[2] * sp;  // along the road's normal (down)
    if (h > 0) {
      heights.push_back(h);
      points.push_back(X);
      road_.push_back(int(i));
    }
  }
  count = int(heights.size());
  if (count < p_.min_ground_points) {
    // Too few in the lane (smooth asphalt): widen the band once.
    if (half_width < 2 * p_.ground_half_width) return groundHeight(R, t, count, 2 * half_width);
    return 0;
  }
  std::vector<double> sorted = heights;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double bw = 0.06 * median;  // kernel width, relative to the scale of this step
  double best = 0, mode = median;
  for (double c : sorted) {
    if (c > 3 * median) break;
    double dens = 0;
    for (double h : heights) {
      const double u = (h - c) / bw;
      if (u > -3 && u < 3) dens += std::exp(-0.5 * u * u);
    }
    if (dens > best) {
      best = dens;
      mode = c;
    }
  }
  // Refine: fit a plane to the points near the mode (the road need not be
  // exactly at the mount's pitch, and a small pitch error biases heights
  // measured along an assumed normal); its distance is the height.
  cv::Vec3d c(0, 0, 0);
  std::vector<cv::Vec3d> road;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < heights.size(); i++)
    if (std::abs(heights[i] - mode) < 2 * bw) {
      road.push_back(points[i]);
      c += points[i];
      road_[kept++] = road_[i];
    }
  road_.resize(kept);
  count = int(road.size());
  if (count < p_.min_ground_points / 2) return 0;
  c *= 1.0 / count;
  cv::Matx33d cov = cv::Matx33d::zeros();
  for (const cv::Vec3d& x : road) cov += (x - c) * (x - c).t();
  cv::Matx31d evals;
  cv::Matx33d evecs;
  cv::eigen(cov, evals, evecs);
  cv::Vec3d n(evecs(2, 0), evecs(2, 1), evecs(2, 2));  // smallest eigenvalue's vector
  const cv::Vec3d n0(0, cp, sp);
  if (n.dot(n0) < 0) n = -n;
  // Trust the fit only when it is close to the mount's normal (within ~8°).
  if (count < p_.min_ground_points || n.dot(n0) < 0.99) {
    double sum = 0;
    for (const cv::Vec3d& x : road) sum += x.dot(n0);
    return sum / count;
  }
  return n.dot(c);
}

bool VisualOdometry::estimate(double dt, OdometryStep& step, cv::Matx33d& R, cv::Vec3d& t) {
  const Intrinsics& k = p_.intrinsics;
  {
    StageTimer timer(profile_, "vo matching");
    matchFeatures(prev_, cur_, p_.features, matches_);
  }
  step.matches = int(matches_.size());
  if (step.matches < p_.min_matches) return false;
  n1_.clear();
  n2_.clear();
  p1_.clear();
  p2_.clear();
  std::vector<double> flow;
  flow.reserve(matches_.size());
  for (const Match& m : matches_) {
    p1_.push_back(prev_.points[std::size_t(m.prev)]);
    p2_.push_back(cur_.points[std::size_t(m.cur)]);
  }
  StageTimer lk_timer(profile_, "vo sub-pixel (LK forward-backward)");
  // Sub-pixel correspondences: the descriptor match seeds a one-level
  // Lucas-Kanade refinement; matches it cannot confirm are dropped.
  // Each frame's derivatives once, not in each of the two calls of both frames.
  const cv::Size window(9, 9);
  if (!prev_pyr_built_) cv::buildOpticalFlowPyramid(prev_gray_, prev_pyr_, window, 0, true);
  cv::buildOpticalFlowPyramid(cur_gray_, cur_pyr_, window, 0, true);
  prev_pyr_built_ = cur_pyr_built_ = true;
  std::vector<cv::Point2f> refined = p2_;
  cv::calcOpticalFlowPyrLK(prev_pyr_, cur_pyr_, p1_, refined, lk_status_, lk_error_, window, 0,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01),
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // Forward-backward check: tracked back, a refined point must land where it started.
  std::vector<cv::Point2f> back = p1_;
  std::vector<uint8_t> back_status;
  cv::calcOpticalFlowPyrLK(cur_pyr_, prev_pyr_, refined, back, back_status, lk_error_, window, 0,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01),
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p1_.size(); i++) {
    const cv::Point2f d = refined[i] - p2_[i], e = back[i] - p1_[i];
    if (!lk_status_[i] || !back_status[i] || d.x * d.x + d.y * d.y > 4.0f || e.x * e.x + e.y * e.y > 0.25f)
      continue;
    p1_[kept] = p1_[i];
    p2_[kept] = refined[i];
    kept++;
  }
  p1_.resize(kept);
  p2_.resize(kept);
  // What does not move with the scene (a bonnet, borders, burned-in text) is
  // learnt from these matches and left out of everything below.
  static_mask_.update(cur_gray_.size(), p1_, p2_);
  kept = 0;
  for (std::size_t i = 0; i < p1_.size(); i++) {
    if (static_mask_.isStatic(p1_[i]) || static_mask_.isStatic(p2_[i])) continue;
    p1_[kept] = p1_[i];
    p2_[kept] = p2_[i];
    kept++;
  }
  p1_.resize(kept);
  p2_.resize(kept);
  lk_timer.stop();
  step.matches = int(kept);
  if (step.matches < p_.min_matches) return false;
  // Standing still is for the near road to say: at speed, the far scene
  // around the focus of expansion hardly moves, and it can be most of the
  // features. Without enough road points, the faster quarter decides.
  const double near_row = k.cy - k.fy * std::tan(road_pitch_) + 0.1 * k.height;
  std::vector<double>& near_flow = near_flow_;
  near_flow.clear();
  for (std::size_t i = 0; i < kept; i++) {
    const cv::Point2f a = p1_[i], b = p2_[i];
    n1_.emplace_back((a.x - k.cx) / k.fx, (a.y - k.cy) / k.fy);
    n2_.emplace_back((b.x - k.cx) / k.fx, (b.y - k.cy) / k.fy);
    const double f = std::hypot(double(b.x - a.x), double(b.y - a.y));
    flow.push_back(f);
    if (b.y > near_row) near_flow.push_back(f);
  }
  double still_flow;
  if (near_flow.size() >= 10) {
    std::nth_element(near_flow.begin(), near_flow.begin() + long(near_flow.size() / 2), near_flow.end());
    still_flow = near_flow[near_flow.size() / 2];
  } else {
    const std::size_t q = flow.size() * 3 / 4;
    std::nth_element(flow.begin(), flow.begin() + long(q), flow.end());
    still_flow = flow[q];
  }
  if (still_flow < p_.stationary_flow_px) {
    step.stationary = true;
    step.inliers = step.matches;
    R = cv::Matx33d::eye();
    t = cv::Vec3d(0, 0, 0);
    return true;
  }

  if (p_.rejection == OdometryParams::Rejection::FivePoint) {
    // The baseline: 5-point RANSAC on all matches, pose from the essential matrix.
    const cv::Matx33d K = k.matrix();
    cv::Mat mask, Rm, tm;
    cv::Mat E = cv::findEssentialMat(p1_, p2_, cv::Mat(K), cv::RANSAC, 0.999, p_.ransac_threshold_px, mask);
    if (E.rows != 3 || E.cols != 3) return false;
    step.inliers = cv::recoverPose(E, p1_, p2_, cv::Mat(K), Rm, tm, mask);
    if (step.inliers < p_.min_matches) return false;
    R = cv::Matx33d(Rm);
    t = cv::Vec3d(tm);
    keepInliers(mask.ptr<uchar>());
    return applyScale(dt, step, R, t);
  }

  // Outliers out with the planar model.
  StageTimer pose_timer(profile_, "vo planar RANSAC + pose refinement");
  RansacParams rp;
  rp.threshold = p_.planar_threshold_px / k.fx;
  rp.seed = frames_ + 1;
  const RansacResult rr = ransacPlanar(n1_, n2_, rp);
  if (!rr.ok || rr.inlier_count < p_.min_matches) return false;
  PlanarMotion planar_refined;
  if (p_.refine == OdometryParams::Refine::Planar)
    planar_refined = refinePlanar(n1_, n2_, rr.inliers, rr.motion);
  keepInliers(rr.inliers.data());
  step.inliers = int(p1_.size());
  const std::vector<cv::Point2f>&q1 = p1_, &q2 = p2_;

  if (p_.refine != OdometryParams::Refine::Planar) {
    // Relative pose from the inliers: normalised 8-point (the paper's step) or
    // the 5-point essential matrix; then the sign of t by cheirality.
    const cv::Matx33d K = k.matrix();
    cv::Matx33d E;
    if (p_.refine == OdometryParams::Refine::EightPoint) {
      cv::Mat F = cv::findFundamentalMat(q1, q2, cv::FM_8POINT);
      if (F.rows != 3) return false;
      E = K.t() * cv::Matx33d(F) * K;
    } else {
      cv::Mat Em = cv::findEssentialMat(q1, q2, cv::Mat(K), cv::RANSAC, 0.9999, 0.75 * p_.ransac_threshold_px);
      if (Em.rows != 3 || Em.cols != 3) return false;
      E = cv::Matx33d(Em);
    }
    // Points count for cheirality however far they are: at 30 fps the
    // baseline is a few decimetres and most of the scene lies beyond the
    // default 50 baselines. (OpenCV's recoverPose picked the same pose on
    // every frame of KITTI 00 and 06 and the dashcam clips, at 2.4 of a
    // 720p frame's 3.2 ms of pose.)
    const int in_front = poseFromEssential(E, n1_, n2_, 1e6, R, t);
    if (in_front < step.inliers / 2) return false;
  } else {
    // Relative pose: the planar model refined by least squares on the inliers.
    R = planar_refined.rotation();
    // X2 = R X1 + t with the camera driving forwards: t points backwards.
    t = -planar_refined.direction();
  }
  pose_timer.stop();
  return applyScale(dt, step, R, t);
}

void VisualOdometry::keepInliers(const uint8_t* inlier) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p1_.size(); i++) {
    if (!inlier[i]) continue;
    p1_[kept] = p1_[i];
    p2_[kept] = p2_[i];
    n1_[kept] = n1_[i];
    n2_[kept] = n2_[i];
    kept++;
  }
  p1_.resize(kept);
  p2_.resize(kept);
  n1_.resize(kept);
  n2_.resize(kept);
}

double VisualOdometry::fitGroundScale(const cv::Matx33d& R, const cv::Vec3d& t_unit, double metres) const {
  // The road points seen in the first frame lie on the plane `height` below
  // the camera at the road pitch; they must reproject onto their matches
  // through that plane's homography. Gauss-Newton (Huber-weighted) on two
  // unknowns: the step length and a small pitch correction of R, to which
  // the far points' vertical flow is very sensitive.
  const double h = p_.mount.height;
  const double sp = std::sin(road_pitch_), cp = std::cos(road_pitch_);
  const double huber = 1.5 / p_.intrinsics.fx;
  cv::Vec2d prm(metres, 0.0);
  const auto residual = [&](const cv::Vec2d& q, int i, cv::Vec2d& r) {
    const cv::Point2d a = n1_[std::size_t(i)], b = n2_[std::size_t(i)];
    const double den = a.y * cp + sp;
    if (den <= 1e-6) return false;
    const cv::Vec3d X = R * (cv::Vec3d(a.x, a.y, 1) * (h / den)) + q[0] * t_unit;
    const double cd = std::cos(q[1]), sd = std::sin(q[1]);
    const double y = cd * X[1] - sd * X[2], z = sd * X[1] + cd * X[2];
    if (z <= 0.1) return false;
    r = cv::Vec2d(X[0] / z - b.x, y / z - b.y);
    return true;
  };
  const cv::Vec2d eps(1e-4 * std::max(metres, 0.01), 1e-5);
  for (int it = 0; it < 10; it++) {
    cv::Matx22d H = cv::Matx22d::zeros();
    cv::Vec2d g(0, 0);
    int used = 0;
    for (int i : road_) {
      cv::Vec2d r, r0, r1;
      if (!residual(prm, i, r) || !residual(prm + cv::Vec2d(eps[0], 0), i, r0) ||
          !residual(prm + cv::Vec2d(0, eps[1]), i, r1))
        continue;
      const cv::Vec2d j0 = (r0 - r) / eps[0], j1 = (r1 - r) / eps[1];
      const double n = cv::norm(r), w = n < huber ? 1.0 : huber / n;
      H += w * cv::Matx22d(j0.dot(j0), j0.dot(j1), j0.dot(j1), j1.dot(j1));
      g += w * cv::Vec2d(j0.dot(r), j1.dot(r));
      used++;
    }
    cv::Vec2d d;
    if (used < p_.min_ground_points / 2 || !cv::solve(H, -g, d, cv::DECOMP_CHOLESKY)) return metres;
    prm += d;
    if (std::abs(d[0]) < 1e-5 * std::abs(prm[0])) break;
  }
  // A fit far from the triangulated estimate is a degenerate one: keep the estimate.
  if (!(prm[0] > 0) || std::abs(prm[0] - metres) > 0.5 * metres) return metres;
  return prm[0];
}

void VisualOdometry::updateRoadPitch(const cv::Vec3d& t_unit, double dt) {
  // The car moves parallel to the road, so the direction of travel seen by
  // the camera gives its pitch to the road; a running mean over a few
  // seconds, starting from the mount's value. Implausible steps (more than
  // ~6 degrees off the mount) are not counted.
  const double measured = std::atan2(t_unit[1], -t_unit[2]);
  if (!(std::abs(measured - p_.mount.pitch) < 0.1)) return;
  // Its vanishing point is the horizon's row, whatever the focal length.
  if (p_.self_calibrate_focal || p_.self_calibrate_height)
    self_calibration_.addHorizon(p_.intrinsics.cy - p_.intrinsics.fy * std::tan(measured));
  if (pitch_from_lanes_) return;
  const double forget = std::exp(-std::max(dt, 0.0) / kRoadPitchTimeConstant);
  road_pitch_weight_ = road_pitch_weight_ * forget + 1;
  road_pitch_ += (measured - road_pitch_) / road_pitch_weight_;
}

void VisualOdometry::followCameraEstimate(double dt) {
  if (!(p_.self_calibrate_focal || p_.self_calibrate_height) || !(dt > 0)) return;
  const CameraEstimate e = self_calibration_.estimate();
  // A relative change of r a second changes the speed by r * speed: at
  // most camera_change_accel.
  const double rate =
      dt * std::min(p_.camera_change_rate, p_.camera_change_accel / std::max(1.0, last_speed_));
  const auto towards = [rate](double now, double target) {
    return now * std::exp(std::clamp(std::log(target / now), -rate, rate));
  };
  if (p_.self_calibrate_focal && e.focal_measured) {
    const double f = towards(p_.intrinsics.fx, e.intrinsics.fx);
    // The horizon stays where it was seen: the pitches are re-expressed.
    const double ratio = p_.intrinsics.fx / f;
    road_pitch_ = std::atan(std::tan(road_pitch_) * ratio);
    p_.mount.pitch = std::atan(std::tan(p_.mount.pitch) * ratio);
    p_.intrinsics.fx = f;
    p_.intrinsics.fy = f * initial_.intrinsics.fy / initial_.intrinsics.fx;
  }
  if (p_.self_calibrate_height && e.height_measured) p_.mount.height = towards(p_.mount.height, e.mount.height);
  // The lane lines' horizon, once seen, outvotes the direction of travel.
  pitch_from_lanes_ = p_.self_calibrate_focal && e.horizon_from_lanes;
  if (pitch_from_lanes_) {
    const double target = std::atan2(p_.intrinsics.cy - e.horizon_row, p_.intrinsics.fy);
    const double most = kLanePitchRate * dt;
    road_pitch_ += std::clamp(target - road_pitch_, -most, most);
  }
}

namespace {
constexpr double kShortStep = 0.5;  // m
}  // namespace

double VisualOdometry::lowestRoadRow() const {
  if (p_.lowest_road_row > 0) return p_.lowest_road_row;
  if (bottom_edge_.known()) return bottom_edge_.lowestRoadRow();
  // Until it is known, the bottom tenth may be a bonnet (Udacity's camera:
  // from row 656 of 720).
  return 0.9 * (p_.intrinsics.height - 1);
}

bool VisualOdometry::applyScale(double dt, OdometryStep& step, const cv::Matx33d& R, cv::Vec3d& t) {
  StageTimer timer(profile_, "vo scale (road points, road view, self-calibration)");
  // Scale from the camera height: triangulated road points' height, then
  // the plane fit on the same points.
  updateRoadPitch(t, dt);
  int ground = 0;
  const double h_unit = groundHeight(R, t, ground, p_.ground_half_width);
  step.ground_points = ground;
  double metres;
  // The road's dense shift first: it needs no corner on the road.
  const double forward = -t[2] / std::max(1e-9, cv::norm(t));  // of the unit step, along the camera axis
  RoadShift road;
  if (p_.scale_from_road_view && forward > 0.5)
    road = road_shift_.measure(prev_gray_, cur_gray_, p_.intrinsics, p_.mount.height, road_pitch_, R,
                               lowestRoadRow(), p_.max_speed * dt);
  step.road_response = road.response;
  if ((p_.self_calibrate_focal || p_.self_calibrate_height) && road.attempted) {
    RoadViewGeometry g;
    g.lateral_step = road_shift_.params().lateral_step;
    g.forward_step = road_shift_.params().forward_step;
    g.nearest = road.nearest;
    g.height = p_.mount.height;
    g.focal = p_.intrinsics.fy;
    g.horizon = p_.intrinsics.cy - p_.intrinsics.fy * std::tan(road_pitch_);
    self_calibration_.addRoadView(road_shift_.currentView(), g, -std::atan2(R(0, 2), R(2, 2)));
  }
  // Many triangulated road points (a textured road) measure the step best
  // (KITTI 00 @50 m: 1.39 % against 2.85 % from the view alone); few are as
  // likely a bonnet's or a kerb's as the road's, and the view decides; so it
  // does until the bonnet's edge is known.
  // A step under half a metre (15 m/s at 30 fps, 5 m/s at 10) is where the
  // view measured worse than the points on rendered drives moving off; the
  // points decide it when there are any. Freeway steps are longer.
  const bool short_step = road.valid && road.forward < kShortStep;
  const bool trusted = h_unit > 0 && ((short_step && ground >= p_.min_ground_points) ||
                                      (bottom_edge_.known() && ground >= p_.trusted_ground_points));
  if (road.valid && road.forward > 0 && !trusted) {
    metres = road.forward / forward;
    step.scale_measured = true;
    step.scale_from_road_view = true;
  } else if (h_unit > 0) {
    metres = p_.mount.height / h_unit;
    metres = fitGroundScale(R, t, metres);
    step.scale_measured = true;
  } else {
    metres = last_speed_ * dt;  // hold the last speed
  }
  if (!(metres >= 0) || metres > p_.max_speed * dt) return false;
  t *= metres;
  step.distance = metres;
  if (dt > 0) last_speed_ = metres / dt;
  return true;
}

OdometryStep VisualOdometry::process(const cv::Mat& gray, double dt) {
  OdometryStep step;
  {
    StageTimer timer(profile_, "vo features");
    extractor_.extract(gray, cur_);
    gray.copyTo(cur_gray_);
  }
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t(0, 0, 0);
  if (have_prev_) {
    step.valid = estimate(dt, step, R, t);
    if (!step.valid) {
      // Predict: the same speed straight on.
      t = cv::Vec3d(0, 0, -last_speed_ * dt);
      R = cv::Matx33d::eye();
    }
  }
  // X_cur = R X_prev + t: the current camera in the previous one's frame is
  // [R^T | -R^T t]; chain it onto the trajectory.
  const cv::Matx33d Rt = R.t();
  const cv::Vec3d c = -(Rt * t);
  if (step.valid) step.advance = c[2];
  const cv::Matx33d R0(pose_(0, 0), pose_(0, 1), pose_(0, 2), pose_(1, 0), pose_(1, 1), pose_(1, 2), pose_(2, 0),
                       pose_(2, 1), pose_(2, 2));
  const cv::Vec3d t0(pose_(0, 3), pose_(1, 3), pose_(2, 3));
  const cv::Matx33d R1 = R0 * Rt;
  const cv::Vec3d t1 = R0 * c + t0;
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) pose_(i, j) = R1(i, j);
    pose_(i, 3) = t1[i];
  }
  if (step.valid && !step.stationary) {
    followCameraEstimate(dt);
    if (!road_pitch_settled_ && ++settle_steps_ % kSettleSteps == 0) {
      road_pitch_settled_ = std::abs(road_pitch_ - settle_ref_pitch_) < kSettledPitchChange;
      settle_ref_pitch_ = road_pitch_;
    }
    // The fixed foreground is learnt from frames of a moving scene only.
    bottom_edge_.update(gray);
  }
  step.yaw = -std::atan2(R(0, 2), R(2, 2));
  step.pitch = std::atan2(-R(1, 2), R(2, 2));
  std::swap(prev_, cur_);
  std::swap(prev_gray_, cur_gray_);
  std::swap(prev_pyr_, cur_pyr_);
  prev_pyr_built_ = cur_pyr_built_;
  cur_pyr_built_ = false;  // built by the next step that needs it
  have_prev_ = true;
  frames_++;
  return step;
}

}  // namespace ppd::odo
