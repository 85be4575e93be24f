#include "ppd/odometry/trajectory_metrics.hpp"
#include "ppd/file.hpp"

#include "ppd/json.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace ppd::odo {

TrajectoryComparison compareTrajectories(const std::vector<EgoSample>& truth, const std::vector<EgoSample>& estimate,
                                         double moving_speed, double stopped_speed, double stopped_tolerance) {
  TrajectoryComparison c;
  const std::size_t n = std::min(truth.size(), estimate.size());
  c.frames = int(n);
  if (n == 0) return c;
  double se = 0, sv = 0, sm = 0;
  for (std::size_t i = 0; i < n; i++) {
    const EgoSample &g = truth[i], &e = estimate[i];
    if (i > 0) c.distance += std::hypot(g.x - truth[i - 1].x, g.z - truth[i - 1].z);
    se += (g.x - e.x) * (g.x - e.x) + (g.z - e.z) * (g.z - e.z);
    if (g.speed > moving_speed && e.valid) {
      const double r = (e.speed - g.speed) / g.speed;
      sv += r * r;
      sm += r;
      c.moving++;
    } else if (g.speed < stopped_speed) {
      c.stopped++;
      c.stopped_max = std::max(c.stopped_max, std::abs(e.speed));
      c.stopped_over += std::abs(e.speed) > stopped_tolerance;
    }
  }
  c.ate_rms = std::sqrt(se / double(n));
  c.endpoint_error = std::hypot(truth[n - 1].x - estimate[n - 1].x, truth[n - 1].z - estimate[n - 1].z);
  if (c.moving) {
    c.speed_rms = std::sqrt(sv / c.moving);
    c.speed_mean = sm / c.moving;
  }
  return c;
}

std::vector<EgoSample> egoSamplesFromPoses(const std::vector<KittiPose>& poses, double dt) {
  std::vector<EgoSample> out(poses.size());
  for (std::size_t i = 0; i < poses.size(); i++) {
    out[i].x = poses[i](0, 3);
    out[i].z = poses[i](2, 3);
    if (i > 0 && dt > 0) {
      const cv::Vec3d a(poses[i - 1](0, 3), poses[i - 1](1, 3), poses[i - 1](2, 3));
      const cv::Vec3d b(poses[i](0, 3), poses[i](1, 3), poses[i](2, 3));
      out[i].speed = cv::norm(b - a) / dt;
    }
  }
  if (out.size() > 1) out[0].speed = out[1].speed;
  return out;
}

namespace {

std::string slurp(const std::string& path) {
  std::optional<std::string> text = readFile(path);
  if (!text) throw std::runtime_error("cannot read " + path);
  return std::move(*text);
}

double number(const Json& o, const char* key, const std::string& where) {
  const Json* v = o.find(key);
  if (!v || !v->isNumber()) throw std::runtime_error(where + ": no number '" + key + "'");
  return v->asNumber();
}

}  // namespace

std::vector<EgoSample> readSimulatorTruth(const std::string& path) {
  const Json doc = Json::parse(slurp(path));
  const Json* frames = doc.find("frames");
  if (!frames || !frames->isArray()) throw std::runtime_error(path + ": no 'frames' array");
  std::vector<EgoSample> out;
  out.reserve(frames->size());
  for (const Json& f : frames->asArray()) {
    const Json* ego = f.find("ego");
    if (!ego || !ego->isObject()) throw std::runtime_error(path + ": a frame without 'ego'");
    // The simulator's world starts at the ego's first pose (x right, z forward).
    out.push_back({number(*ego, "x", path), number(*ego, "z", path), number(*ego, "speed", path), true});
  }
  if (!out.empty()) {
    const EgoSample first = out.front();
    for (EgoSample& s : out) {
      s.x -= first.x;
      s.z -= first.z;
    }
  }
  return out;
}

std::vector<EgoSample> readEgoMotionLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<EgoSample> out;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    line_no++;
    if (line.empty()) continue;
    const Json doc = Json::parse(line);
    const Json* e = doc.find("ego_motion");
    EgoSample s;
    s.valid = false;
    if (e && e->isObject()) {
      const std::string where = path + ":" + std::to_string(line_no);
      s.x = number(*e, "x", where);
      s.z = number(*e, "z", where);
      s.speed = number(*e, "speed", where);
      const Json* v = e->find("valid");
      s.valid = v && v->isBool() && v->asBool();
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace ppd::odo
