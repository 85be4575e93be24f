#include "ppd/events/subevents.hpp"

#include "json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ppd::ev {

namespace {

enum Feature { kSpeed, kAccel, kYawRate, kX, kAbsX, kZ, kVxToward, kVz, kObjSpeed, kHeadway, kTtc };

// Where the ego car's front bumper is, ahead of the camera (docs/events.md):
// headway and time to collision are about the gap in front of it.
constexpr double kEgoFront = 2.0;

}  // namespace

const std::vector<FeatureSpec>& featureSpecs() {
  // Ranges cover what a car in town shows; values outside fall in the end bins.
  static const std::vector<FeatureSpec> specs = {
      {"speed", 0, 30, 30},        // m/s
      {"accel", -8, 6, 28},        // m/s²
      {"yaw_rate", -0.8, 0.8, 32}, // rad/s (the orientation feature of the ego car)
      {"x", -10, 10, 40},          // m, track lateral (relative XY)
      {"abs_x", 0, 10, 20},        // m, either side alike
      {"z", -30, 90, 60},          // m, track forward (relative XY)
      {"vx_toward", -3, 3, 24},    // m/s towards the ego's lane centre (track orientation)
      {"vz", -40, 20, 60},         // m/s, track forward relative velocity
      {"obj_speed", -30, 40, 35},  // m/s, the track's own forward speed (negative: oncoming)
      {"headway", 0, 5, 25},       // s, gap over ego speed
      {"ttc", 0, 10, 20},          // s, gap over closing speed
  };
  return specs;
}

int featureIndex(const std::string& name) {
  const auto& s = featureSpecs();
  for (std::size_t i = 0; i < s.size(); i++)
    if (s[i].name == name) return int(i);
  return -1;
}

const std::vector<SubEventSpec>& vocabulary() {
  using C = ObjectClass;
  static const std::vector<SubEventSpec> v = {
      // The paper's nine, the ego car being "the car".
      // Few features each: naive Bayes counts correlated ones twice (closing
      // speed and the car's own speed would both say "the car being passed"
      // long before it is near).
      {"passing-car", true, {C::Vehicle}, {"abs_x", "z", "vz"}},
      {"passed-by-car", true, {C::Vehicle}, {"abs_x", "z", "vz", "obj_speed"}},
      {"in-front-of-car", true, {C::Vehicle}, {"abs_x", "z", "vz"}},
      {"behind-car", true, {C::Vehicle}, {"x", "z", "vz", "obj_speed"}},
      {"side-by-side", true, {C::Vehicle}, {"abs_x", "z", "obj_speed"}},
      {"accelerating", false, {}, {"accel", "speed"}},
      {"decelerating", false, {}, {"accel", "speed"}},
      {"stopped", false, {}, {"speed", "accel"}},
      {"pedestrian-in-front", true, {C::Pedestrian}, {"x", "z", "vz"}},
      // Added for the events beyond the paper's (and the harsh ones in it).
      {"hard-braking", false, {}, {"accel", "speed"}},
      {"hard-accelerating", false, {}, {"accel", "speed"}},
      {"close-following", true, {C::Vehicle}, {"headway", "x", "obj_speed", "speed"}},
      {"closing-fast", true, {C::Vehicle, C::Pedestrian}, {"ttc", "x", "vz"}},
      {"moving-into-lane", true, {C::Vehicle}, {"vx_toward", "abs_x", "z", "obj_speed"}},
      {"turning-left", false, {}, {"yaw_rate", "speed"}},
      {"turning-right", false, {}, {"yaw_rate", "speed"}},
  };
  return v;
}

int subEventIndex(const std::string& name) {
  const auto& v = vocabulary();
  for (std::size_t i = 0; i < v.size(); i++)
    if (v[i].name == name) return int(i);
  return -1;
}

void windowFeatures(const EgoWindow& e, const TrackWindow* t, std::vector<double>& out) {
  out.assign(featureSpecs().size(), 0.0);
  out[kSpeed] = e.speed;
  out[kAccel] = e.accel;
  out[kYawRate] = e.yaw_rate;
  if (!t) return;
  out[kX] = t->x;
  out[kAbsX] = std::abs(t->x);
  out[kZ] = t->z;
  out[kVxToward] = t->x > 0 ? -t->vx : t->vx;
  out[kVz] = t->vz;
  out[kObjSpeed] = e.speed + t->vz;
  const double gap = std::max(0.0, t->z - kEgoFront);
  out[kHeadway] = t->z > 0 ? gap / std::max(e.speed, 0.5) : 5.0;
  const double closing = -t->vz;
  out[kTtc] = t->z > 0 && closing > 0.1 ? std::min(10.0, gap / closing) : 10.0;
}

// ---------------------------------------------------------------------------

NaiveBayes::NaiveBayes(const std::vector<int>& features) : features_(features) {
  for (int c = 0; c < 2; c++)
    for (int f : features_) counts_[c].emplace_back(std::size_t(featureSpecs()[std::size_t(f)].bins), 0);
}

namespace {
int binOf(const FeatureSpec& s, double v) {
  if (!std::isfinite(v)) return 0;
  const int b = int(std::floor((v - s.lo) / (s.hi - s.lo) * s.bins));
  return std::clamp(b, 0, s.bins - 1);
}
}  // namespace

void NaiveBayes::add(const std::vector<double>& all, bool positive) {
  n_[positive]++;
  for (std::size_t k = 0; k < features_.size(); k++) {
    const FeatureSpec& s = featureSpecs()[std::size_t(features_[k])];
    counts_[positive][k][std::size_t(binOf(s, all[std::size_t(features_[k])]))]++;
  }
}

double NaiveBayes::posterior(const std::vector<double>& all) const {
  // Log odds: prior and per-feature likelihood ratios, all Laplace-smoothed so
  // that an empty bin is unlikely, not impossible. A value no example of
  // either class ever had says nothing: smoothed, it would count for the
  // rarer class by the ratio of the two classes' sizes (a real car two lanes
  // over, further than any simulated one, read as a pass).
  double lo = std::log((n_[1] + 1.0) / (n_[0] + 1.0));
  for (std::size_t k = 0; k < features_.size(); k++) {
    const FeatureSpec& s = featureSpecs()[std::size_t(features_[k])];
    const std::size_t b = std::size_t(binOf(s, all[std::size_t(features_[k])]));
    if (counts_[0][k][b] == 0 && counts_[1][k][b] == 0) continue;
    const double p1 = (counts_[1][k][b] + 1.0) / (n_[1] + s.bins);
    const double p0 = (counts_[0][k][b] + 1.0) / (n_[0] + s.bins);
    lo += std::log(p1 / p0);
  }
  return 1.0 / (1.0 + std::exp(-lo));
}

Json NaiveBayes::toJson() const {
  Json j = Json::object();
  j["negatives"] = Json(n_[0]);
  j["positives"] = Json(n_[1]);
  Json hist = Json::array();
  for (std::size_t k = 0; k < features_.size(); k++) {
    Json h = Json::object();
    h["feature"] = Json(featureSpecs()[std::size_t(features_[k])].name);
    for (int c = 0; c < 2; c++) {
      Json a = Json::array();
      for (long long n : counts_[c][k]) a.push(Json(n));
      h[c ? "positive" : "negative"] = std::move(a);
    }
    hist.push(std::move(h));
  }
  j["histograms"] = std::move(hist);
  return j;
}

namespace {
using fields::need;
long long toCount(const Json& v) {
  if (!v.isNumber() || v.asNumber() < 0 || v.asNumber() != std::floor(v.asNumber()))
    throw std::runtime_error("a count is not a non-negative integer");
  return (long long)v.asNumber();
}
}  // namespace

NaiveBayes NaiveBayes::fromJson(const Json& j, const std::vector<int>& features) {
  NaiveBayes nb(features);
  nb.n_[0] = toCount(need(j, "negatives"));
  nb.n_[1] = toCount(need(j, "positives"));
  const Json& hist = need(j, "histograms");
  if (!hist.isArray() || hist.size() != features.size())
    throw std::runtime_error("histograms do not match the sub-event's features");
  for (std::size_t k = 0; k < features.size(); k++) {
    const Json& h = hist.asArray()[k];
    const FeatureSpec& s = featureSpecs()[std::size_t(features[k])];
    if (!need(h, "feature").isString() || need(h, "feature").asString() != s.name)
      throw std::runtime_error("histogram " + std::to_string(k) + " is not of feature " + s.name);
    for (int c = 0; c < 2; c++) {
      const Json& a = need(h, c ? "positive" : "negative");
      if (!a.isArray() || a.size() != std::size_t(s.bins))
        throw std::runtime_error("histogram of " + s.name + " has the wrong number of bins");
      for (std::size_t b = 0; b < a.size(); b++) nb.counts_[c][k][b] = toCount(a.asArray()[b]);
    }
  }
  return nb;
}

// ---------------------------------------------------------------------------

SubEventModel::SubEventModel() {
  for (const SubEventSpec& s : vocabulary()) {
    std::vector<int> f;
    for (const std::string& n : s.features) f.push_back(featureIndex(n));
    classifiers.emplace_back(f);
  }
}

Json SubEventModel::toJson() const {
  Json j = Json::object();
  j["window"] = Json(settings.window);
  j["threshold"] = Json(settings.threshold);
  j["gap"] = Json(settings.gap);
  j["track_timeout"] = Json(settings.track_timeout);
  Json list = Json::array();
  for (std::size_t i = 0; i < classifiers.size(); i++) {
    Json c = classifiers[i].toJson();
    c["name"] = Json(vocabulary()[i].name);
    list.push(std::move(c));
  }
  j["classifiers"] = std::move(list);
  return j;
}

SubEventModel SubEventModel::fromJson(const Json& j) {
  SubEventModel m;
  auto num = [&](const char* key, double lo, double hi) { return fields::number(j, key, lo, hi); };
  m.settings.window = num("window", 0.05, 10);
  m.settings.threshold = num("threshold", 0, 1);
  m.settings.gap = num("gap", 0, 10);
  m.settings.track_timeout = num("track_timeout", 0, 60);
  const Json& list = need(j, "classifiers");
  if (!list.isArray()) throw std::runtime_error("\"classifiers\" is not an array");
  for (const Json& c : list.asArray()) {
    const Json& name = need(c, "name");
    const int k = name.isString() ? subEventIndex(name.asString()) : -1;
    if (k < 0) throw std::runtime_error("unknown sub-event " + (name.isString() ? name.asString() : "?"));
    m.classifiers[std::size_t(k)] = NaiveBayes::fromJson(c, m.classifiers[std::size_t(k)].features());
  }
  return m;
}

// ---------------------------------------------------------------------------

SubEventDetector::SubEventDetector(const SubEventModel* model, Observer observer)
    : model_(model), observer_(std::move(observer)) {
  const auto& v = vocabulary();
  ego_runs_.resize(v.size());
  for (std::size_t i = 0; i < v.size(); i++) (v[i].per_track ? track_types_ : ego_types_).push_back(int(i));
}

void SubEventDetector::step(int type, uint64_t actor, ObjectClass cls, Run& run, double p, double missing) {
  // Only time the object was seen counts towards the gap: a track missed for
  // a moment (a car growing out of the detector's reach as it is passed) is
  // no evidence that what it was doing ended.
  const bool ended = run.open && now_ - run.last_above - run.unseen - missing > model_->settings.gap;
  if (p > model_->settings.threshold) {
    if (ended) close(type, actor, cls, run);
    if (!run.open) {
      run.open = true;
      run.start = now_;
      run.sum = 0;
      run.n = 0;
    }
    run.last_above = now_;
    run.unseen = 0;
    run.sum += p;
    run.n++;
  } else if (ended) {
    close(type, actor, cls, run);
  }
}

void SubEventDetector::close(int type, uint64_t actor, ObjectClass cls, Run& run) {
  if (!run.open) return;
  SubEventInterval s;
  s.type = type;
  s.actor = actor;
  s.actor_class = cls;
  s.start = run.start;
  s.end = run.last_above;
  s.confidence = run.n ? run.sum / run.n : 0;
  closed_.push_back(s);
  run.open = false;
}

void SubEventDetector::push(const FrameObs& f) {
  const double w = model_->settings.window;
  ego_.push_back({f.index, f.t, f.speed, f.accel, f.yaw_rate});
  s_speed_ += f.speed;
  s_accel_ += f.accel;
  s_yaw_ += f.yaw_rate;
  while (ego_.size() > 1 && ego_.front().t <= f.t - w) {
    s_speed_ -= ego_.front().speed;
    s_accel_ -= ego_.front().accel;
    s_yaw_ -= ego_.front().yaw_rate;
    ego_.pop_front();
  }
  // Decisions belong to the window's centre frame, whose window is symmetric.
  const Sample& centre = ego_[ego_.size() / 2];
  now_ = centre.t;
  const double n = double(ego_.size());
  const EgoWindow ew{s_speed_ / n, s_accel_ / n, s_yaw_ / n};
  const auto& voc = vocabulary();

  windowFeatures(ew, nullptr, features_);
  for (int k : ego_types_) {
    if (observer_) observer_(k, 0, centre.index, features_);
    else step(k, 0, ObjectClass::None, ego_runs_[std::size_t(k)],
                     model_->classifiers[std::size_t(k)].posterior(features_));
  }

  for (const TrackObs& t : f.tracks) {
    // No road position yet (ppdtrack's NaN): nothing seen of it this frame.
    // A NaN in the window's sums would stay there for the track's life.
    if (!std::isfinite(t.x) || !std::isfinite(t.z) || !std::isfinite(t.vx) || !std::isfinite(t.vz)) continue;
    TrackState& s = tracks_[t.id];
    if (s.runs.empty()) s.runs.resize(voc.size());
    s.cls = t.cls;
    // Frames it was missing from: not seen, so not evidence of anything ending.
    const double missed = last_frame_t_ - s.last_seen;
    if (missed > 0)
      for (Run& r : s.runs)
        if (r.open) r.unseen += missed;
    s.window.push_back({f.t, t.x, t.z, t.vx, t.vz});
    s.sx += t.x;
    s.sz += t.z;
    s.svx += t.vx;
    s.svz += t.vz;
    s.last_seen = f.t;
  }
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    TrackState& s = it->second;
    while (!s.window.empty() && s.window.front().t <= f.t - w) {
      s.sx -= s.window.front().x;
      s.sz -= s.window.front().z;
      s.svx -= s.window.front().vx;
      s.svz -= s.window.front().vz;
      s.window.pop_front();
    }
    if (f.t - s.last_seen > model_->settings.track_timeout) {
      for (int k : track_types_) close(k, it->first, s.cls, s.runs[std::size_t(k)]);
      it = tracks_.erase(it);
      continue;
    }
    if (s.window.empty()) {  // missed lately: no new decision, intervals stay as they are
      ++it;
      continue;
    }
    const double m = double(s.window.size());
    const TrackWindow tw{s.cls, s.sx / m, s.sz / m, s.svx / m, s.svz / m};
    windowFeatures(ew, &tw, features_);
    for (int k : track_types_) {
      const auto& cl = voc[std::size_t(k)].classes;
      if (std::find(cl.begin(), cl.end(), s.cls) == cl.end()) continue;
      if (observer_) observer_(k, it->first, centre.index, features_);
      else step(k, it->first, s.cls, s.runs[std::size_t(k)],
                       model_->classifiers[std::size_t(k)].posterior(features_), f.t - s.last_seen);
    }
    ++it;
  }
  last_frame_t_ = f.t;
}

void SubEventDetector::finish() {
  for (int k : ego_types_) close(k, 0, ObjectClass::None, ego_runs_[std::size_t(k)]);
  for (auto& [id, s] : tracks_)
    for (int k : track_types_) close(k, id, s.cls, s.runs[std::size_t(k)]);
  tracks_.clear();
}

std::vector<SubEventInterval> SubEventDetector::takeClosed() {
  std::vector<SubEventInterval> out;
  out.swap(closed_);
  return out;
}

std::vector<SubEventInterval> SubEventDetector::openIntervals() const {
  std::vector<SubEventInterval> out;
  auto add = [&](int k, uint64_t actor, ObjectClass cls, const Run& r) {
    if (!r.open) return;
    out.push_back({k, actor, cls, r.start, r.last_above, r.n ? r.sum / r.n : 0});
  };
  for (int k : ego_types_) add(k, 0, ObjectClass::None, ego_runs_[std::size_t(k)]);
  for (const auto& [id, s] : tracks_)
    for (int k : track_types_) add(k, id, s.cls, s.runs[std::size_t(k)]);
  return out;
}

std::vector<SubEventInterval> detectSubEvents(const SubEventModel& model,
                                              const std::vector<FrameObs>& frames) {
  SubEventDetector d(&model);
  std::vector<SubEventInterval> out;
  for (const FrameObs& f : frames) {
    d.push(f);
    for (auto& s : d.takeClosed()) out.push_back(s);
  }
  d.finish();
  for (auto& s : d.takeClosed()) out.push_back(s);
  std::sort(out.begin(), out.end(), [](const SubEventInterval& a, const SubEventInterval& b) {
    return a.start != b.start ? a.start < b.start : a.type != b.type ? a.type < b.type : a.actor < b.actor;
  });
  return out;
}

}  // namespace ppd::ev
