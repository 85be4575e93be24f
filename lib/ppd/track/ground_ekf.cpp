#include "ppd/track/ground_ekf.hpp"

#include <cmath>
#include <limits>

namespace ppd::track {

cv::Vec2d EgoPose::toWorld(const cv::Vec2d& e) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {x + e[0] * c + e[1] * s, z - e[0] * s + e[1] * c};
}

cv::Vec2d EgoPose::toEgo(const cv::Vec2d& w) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double dx = w[0] - x, dz = w[1] - z;
  return {dx * c - dz * s, dx * s + dz * c};
}

cv::Vec2d EgoPose::velocity() const { return {speed * std::sin(yaw), speed * std::cos(yaw)}; }

namespace {

// R (ego axes -> world axes) for a heading, acting on (X, Z).
cv::Matx22d egoToWorld(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c, s, -s, c};
}

bool finite(const cv::Matx22d& m) {
  for (double v : m.val)
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

cv::Matx22d GroundKalmanFilter::measurementCovariance(const GroundPlane& road, const cv::Point2d& pixel,
                                                      double sigma_px) {
  const cv::Matx33d& H = road.imageToGroundMatrix();
  const cv::Vec3d p(pixel.x, pixel.y, 1.0);
  const cv::Vec3d q = H * p;
  const double inf = std::numeric_limits<double>::infinity();
  if (!(q[2] > 1e-12)) return {inf, 0, 0, inf};
  // d(q0/q2, q1/q2) / d(u, v)
  const double w2 = q[2] * q[2];
  cv::Matx22d J;
  for (int r = 0; r < 2; r++)
    for (int c = 0; c < 2; c++) J(r, c) = (H(r, c) * q[2] - H(2, c) * q[r]) / w2;
  return J * J.t() * (sigma_px * sigma_px);
}

cv::Matx22d GroundKalmanFilter::nominalCovariance(const cv::Vec2d& g, double sigma_px, double focal, double height) {
  const double r = std::hypot(g[0], g[1]);
  if (!(r > 1e-6)) return cv::Matx22d::eye() * std::pow(sigma_px / focal, 2);
  const double along = r * r * sigma_px / (focal * height), across = r * sigma_px / focal;
  const cv::Vec2d u(g[0] / r, g[1] / r);  // line of sight
  const cv::Matx22d uu(u[0] * u[0], u[0] * u[1], u[0] * u[1], u[1] * u[1]);
  return uu * (along * along) + (cv::Matx22d::eye() - uu) * (across * across);
}

namespace {
// The velocity's component across unit-less `direction` (zero when it has no length).
cv::Vec2d across(const cv::Vec2d& v, const cv::Vec2d& direction) {
  const double n = cv::norm(direction);
  if (!(n > 0)) return {0, 0};
  const cv::Vec2d u = direction / n;
  return v - v.dot(u) * u;
}
}  // namespace

cv::Vec2d GroundKalmanFilter::positionAlong(const cv::Vec2d& direction, double since) const {
  // A constant-velocity prediction: undo what the velocity across added.
  return position() - across(velocity(), direction) * std::max(0.0, since);
}

void GroundKalmanFilter::keepAlong(const cv::Vec2d& direction, double since) {
  if (!initialised_) return;
  const cv::Vec2d p = positionAlong(direction, since), v = velocity() - across(velocity(), direction);
  x_(0) = p[0];
  x_(1) = p[1];
  x_(2) = v[0];
  x_(3) = v[1];
}

void GroundKalmanFilter::predict(double dt) {
  if (!initialised_ || !(dt > 0)) return;
  cv::Matx44d F = cv::Matx44d::eye();
  F(0, 2) = F(1, 3) = dt;
  const double q = p_.accel_noise * p_.accel_noise;
  cv::Matx44d Q = cv::Matx44d::zeros();
  for (int k = 0; k < 2; k++) {
    Q(k, k) = q * dt * dt * dt / 3;
    Q(k, k + 2) = Q(k + 2, k) = q * dt * dt / 2;
    Q(k + 2, k + 2) = q * dt;
  }
  x_ = F * x_;
  P_ = F * P_ * F.t() + Q;
  since_correct_ += dt;
}

bool GroundKalmanFilter::correct(const cv::Vec2d& g, const cv::Point2d& pixel, double box_height,
                                 const GroundPlane& road, const EgoPose& ego) {
  const double sigma = p_.pixel_noise + p_.pixel_noise_height * std::max(0.0, box_height);
  return correct(g, measurementCovariance(road, pixel, sigma), ego);
}

bool GroundKalmanFilter::correct(const cv::Vec2d& g, const cv::Matx22d& cov_ego, const EgoPose& ego) {
  if (!std::isfinite(g[0]) || !std::isfinite(g[1]) || !finite(cov_ego)) return false;
  if (std::hypot(g[0], g[1]) > p_.max_range) return false;
  const cv::Matx22d R = egoToWorld(ego.yaw);
  const cv::Matx22d Rm = R * cov_ego * R.t();
  const cv::Vec2d z = ego.toWorld(g);
  if (!initialised_) {
    x_ = {z[0], z[1], 0, 0};
    P_ = cv::Matx44d::zeros();
    for (int r = 0; r < 2; r++)
      for (int c = 0; c < 2; c++) P_(r, c) = Rm(r, c);
    P_(2, 2) = P_(3, 3) = p_.initial_speed * p_.initial_speed;
    initialised_ = true;
    last_velocity_ = {0, 0};
    acceleration_ = {0, 0};
    since_correct_ = 0;
    return true;
  }
  // H = [I 0]: S = P_pp + R, K = P[:, p] S^-1.
  cv::Matx22d S;
  for (int r = 0; r < 2; r++)
    for (int c = 0; c < 2; c++) S(r, c) = P_(r, c) + Rm(r, c);
  const cv::Matx22d Si = S.inv();
  cv::Matx<double, 4, 2> PHt;
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 2; c++) PHt(r, c) = P_(r, c);
  const cv::Matx<double, 4, 2> K = PHt * Si;
  const cv::Vec2d innovation(z[0] - x_(0), z[1] - x_(1));
  x_ += K * innovation;
  // Joseph form, P = (I - KH) P (I - KH)' + K R K': stays symmetric and
  // positive under rounding.
  cv::Matx44d IKH = cv::Matx44d::eye();
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 2; c++) IKH(r, c) -= K(r, c);
  P_ = IKH * P_ * IKH.t() + K * Rm * K.t();

  const cv::Vec2d v = velocity();
  if (since_correct_ > 0) {
    const cv::Vec2d a = (v - last_velocity_) * (1.0 / since_correct_);
    const double alpha = std::exp(-since_correct_ / std::max(1e-3, p_.accel_time));
    acceleration_ = alpha * acceleration_ + (1 - alpha) * a;
  }
  last_velocity_ = v;
  since_correct_ = 0;
  if (std::hypot(v[0], v[1]) >= p_.min_heading_speed) heading_ = std::atan2(v[0], v[1]);
  return true;
}

double GroundKalmanFilter::mahalanobis2(const cv::Vec2d& g, const cv::Matx22d& cov_ego, const EgoPose& ego) const {
  if (!initialised_) return 0;
  const cv::Matx22d R = egoToWorld(ego.yaw);
  const cv::Matx22d Rm = R * cov_ego * R.t();
  const cv::Vec2d z = ego.toWorld(g);
  cv::Matx22d S;
  for (int r = 0; r < 2; r++)
    for (int c = 0; c < 2; c++) S(r, c) = P_(r, c) + Rm(r, c);
  const cv::Vec2d d(z[0] - x_(0), z[1] - x_(1));
  return (d.t() * S.inv() * d)(0);
}

GroundState GroundKalmanFilter::state(const EgoPose& ego) const {
  GroundState s;
  s.world = position();
  s.world_velocity = velocity();
  s.world_acceleration = acceleration_;
  s.heading = heading_;
  s.ego_heading = std::remainder(heading_ - ego.yaw, 2 * M_PI);
  s.ego = ego.toEgo(s.world);
  // d/dt of R^T (x - p): R^T (v - v_ego) plus the turn of the ego axes.
  const cv::Vec2d dv = s.world_velocity - ego.velocity();
  const double c = std::cos(ego.yaw), sn = std::sin(ego.yaw);
  s.ego_velocity = {dv[0] * c - dv[1] * sn - ego.yaw_rate * s.ego[1], dv[0] * sn + dv[1] * c + ego.yaw_rate * s.ego[0]};
  s.range = std::hypot(s.ego[0], s.ego[1]);
  return s;
}

}  // namespace ppd::track
