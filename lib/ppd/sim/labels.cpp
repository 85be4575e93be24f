#include "ppd/sim/labels.hpp"

#include "ppd/vocabulary.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace ppd::sim {

namespace {

// Maximal runs [first, last] of frames where pred(i) holds.
template <class Pred>
std::vector<std::pair<std::size_t, std::size_t>> runs(std::size_t n, Pred pred) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t i = 0;
  while (i < n) {
    if (!pred(i)) {
      i++;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < n && pred(j + 1)) j++;
    out.emplace_back(i, j);
    i = j + 1;
  }
  return out;
}

const ObjectState* findObject(const FrameState& f, int index) {
  for (const ObjectState& o : f.objects)
    if (o.index == index) return &o;
  return nullptr;
}

class Labeller {
 public:
  Labeller(const ChapterTrajectory& c, const EventRules& r)
      : c_(c), f_(c.frames), r_(r), w_(c.road.spec().lane_width) {
    fps_ = f_.size() > 1 ? 1.0 / (f_[1].t - f_[0].t) : 30.0;
    for (const FrameState& f : f_)
      for (const ObjectState& o : f.objects) ids_[o.index] = o.id;
  }

  std::vector<LabelledEvent> all() {
    std::vector<LabelledEvent> ev;
    suddenStops(ev);
    longStops(ev);
    suddenAccelerations(ev);
    passes(ev);
    cutIns(ev);
    tailgating(ev);
    nearCollisions(ev);
    std::sort(ev.begin(), ev.end(), [](const LabelledEvent& a, const LabelledEvent& b) {
      return a.first_frame != b.first_frame ? a.first_frame < b.first_frame : a.type < b.type;
    });
    return ev;
  }

 private:
  LabelledEvent make(const std::string& type, std::size_t a, std::size_t b) const {
    LabelledEvent e;
    e.type = type;
    e.first_frame = f_[a].index;
    e.last_frame = f_[b].index;
    e.t_start = f_[a].t;
    e.t_end = f_[b].t;
    double sum = 0;
    for (std::size_t i = a; i <= b; i++) sum += f_[i].ego.speed;
    e.mean_speed = sum / double(b - a + 1);
    e.distance = f_[b].ego.distance - f_[a].ego.distance;
    e.start = f_[a].ego.pose;
    e.end = f_[b].ego.pose;
    return e;
  }

  void addActor(LabelledEvent& e, int index) const {
    e.actor_indices.push_back(index);
    auto it = ids_.find(index);
    e.actors.push_back(it != ids_.end() ? it->second : "");
  }

  static bool isVehicle(const ObjectState& o) { return o.kind != ActorKind::Pedestrian; }
  double ahead(const FrameState& f, const ObjectState& o) const { return o.s - f.ego.s; }
  bool sameLane(const FrameState& f, const ObjectState& o) const {
    return std::abs(o.d - f.ego.d) < 0.5 * w_;
  }
  // A lane beside ours, the next or the one beyond: on a freeway a car
  // passing two lanes over is a pass as a driver sees it.
  bool besideLane(const FrameState& f, const ObjectState& o) const {
    const double dd = std::abs(o.d - f.ego.d);
    return dd >= 0.5 * w_ && dd <= r_.pass_lanes * w_;
  }
  // Gap from the ego's front bumper to the near end of `o`, along the road.
  double gap(const FrameState& f, const ObjectState& o) const {
    return ahead(f, o) - 0.5 * o.length - r_.ego_front;
  }

  void suddenStops(std::vector<LabelledEvent>& ev) const {
    for (auto [a, b] : runs(f_.size(), [&](std::size_t i) { return f_[i].ego.accel_long <= -r_.braking; })) {
      std::size_t peak = a;
      for (std::size_t i = a; i <= b; i++)
        if (f_[i].ego.accel_long < f_[peak].ego.accel_long) peak = i;
      if (-f_[peak].ego.accel_long < r_.sudden_stop_peak) continue;
      std::size_t stop = peak;
      while (stop < f_.size() && f_[stop].ego.speed >= r_.stop_speed &&
             f_[stop].t - f_[peak].t <= r_.sudden_stop_window)
        stop++;
      if (stop >= f_.size() || f_[stop].ego.speed >= r_.stop_speed) continue;
      // The cause: the nearest pedestrian in the ego's path or vehicle in its
      // lane ahead during the stop.
      int cause = -1;
      double best = 1e18;
      bool cause_ped = false;
      for (std::size_t i = a; i <= stop; i++) {
        for (const ObjectState& o : f_[i].objects) {
          const double dz = ahead(f_[i], o);
          if (o.oncoming || dz <= 0) continue;
          const bool ped = !isVehicle(o);
          const bool in_path = ped ? std::abs(o.d - f_[i].ego.d) < r_.path_half_width &&
                                         dz < r_.cause_pedestrian_range
                                   : sameLane(f_[i], o) && dz < r_.cause_vehicle_range;
          if (in_path && dz < best) {
            best = dz;
            cause = o.index;
            cause_ped = ped;
          }
        }
      }
      const std::string type = cause < 0 ? event_type::kSuddenStop
                               : cause_ped ? event_type::kSuddenStopPedestrian
                                           : event_type::kSuddenStopVehicle;
      LabelledEvent e = make(type, a, stop);
      if (cause >= 0) {
        addActor(e, cause);
        e.cause = cause_ped ? "pedestrian" : "vehicle";
      }
      e.stop_distance = f_[stop].ego.distance - f_[a].ego.distance;
      e.peak_deceleration = -f_[peak].ego.accel_long;
      ev.push_back(e);
    }
  }

  void longStops(std::vector<LabelledEvent>& ev) const {
    for (auto [a, b] : runs(f_.size(), [&](std::size_t i) { return f_[i].ego.speed < r_.long_stop_speed; }))
      if (f_[b].t - f_[a].t >= r_.long_stop_duration) ev.push_back(make(event_type::kLongStopping, a, b));
  }

  void suddenAccelerations(std::vector<LabelledEvent>& ev) const {
    for (auto [a, b] : runs(f_.size(), [&](std::size_t i) { return f_[i].ego.accel_long >= r_.accelerating; })) {
      double hold = 0;
      for (std::size_t i = a; i <= b; i++)
        if (f_[i].ego.accel_long >= r_.sudden_accel_peak) hold += 1.0 / fps_;
      if (hold + 1e-9 >= r_.sudden_accel_hold) ev.push_back(make(event_type::kSuddenAcceleration, a, b));
    }
  }

  // Frames of one object, in order, with the index into f_.
  std::vector<std::pair<std::size_t, const ObjectState*>> track(int index) const {
    std::vector<std::pair<std::size_t, const ObjectState*>> t;
    for (std::size_t i = 0; i < f_.size(); i++)
      if (const ObjectState* o = findObject(f_[i], index)) t.emplace_back(i, o);
    return t;
  }

  void passes(std::vector<LabelledEvent>& ev) const {
    for (const auto& [index, id] : ids_) {
      auto tr = track(index);
      if (tr.empty() || !isVehicle(*tr[0].second) || tr[0].second->oncoming) continue;
      for (std::size_t k = 1; k < tr.size(); k++) {
        const double prev = ahead(f_[tr[k - 1].first], *tr[k - 1].second);
        const double cur = ahead(f_[tr[k].first], *tr[k].second);
        const bool down = prev > 0 && cur <= 0, up = prev <= 0 && cur > 0;
        if (!(down || up) || !besideLane(f_[tr[k].first], *tr[k].second)) continue;
        // Overtake: from pass_far ahead (or the first frame) to pass_near behind.
        // Overtaken: from pass_near behind to pass_far ahead.
        const double from = down ? r_.pass_far : -r_.pass_near;
        const double to = down ? -r_.pass_near : r_.pass_far;
        // At or past `lim`: ahead of it when it is ahead of the ego, else behind it.
        auto beyond = [&](std::size_t j, double lim) {
          const double z = ahead(f_[tr[j].first], *tr[j].second);
          return lim > 0 ? z >= lim : z <= lim;
        };
        std::size_t s = k;
        while (s > 0 && !beyond(s, from)) s--;
        std::size_t e = k;
        while (e + 1 < tr.size() && !beyond(e, to)) e++;
        if (!beyond(e, to)) continue;  // not completed within the chapter
        // It must have been at least pass_near on the other side before.
        bool was_near = false;
        for (std::size_t j = s; j <= k; j++) {
          const double z = ahead(f_[tr[j].first], *tr[j].second);
          was_near |= down ? z >= r_.pass_near : z <= -r_.pass_near;
        }
        if (!was_near) continue;
        LabelledEvent le = make(down ? event_type::kOvertake : event_type::kOvertaken, tr[s].first, tr[e].first);
        addActor(le, index);
        le.cause = "vehicle";
        ev.push_back(le);
      }
    }
  }

  void cutIns(std::vector<LabelledEvent>& ev) const {
    for (const auto& [index, id] : ids_) {
      auto tr = track(index);
      if (tr.size() < 2 || !isVehicle(*tr[0].second) || tr[0].second->oncoming) continue;
      auto lateral = [&](std::size_t k) {
        const std::size_t j = std::min(k + 1, tr.size() - 1), i = j - 1;
        return (tr[j].second->d - tr[i].second->d) * fps_;
      };
      for (auto [a, b] : runs(tr.size(), [&](std::size_t k) { return std::abs(lateral(k)) > r_.lateral_motion; })) {
        const FrameState& fa = f_[tr[a].first];
        const FrameState& fb = f_[tr[b].first];
        const bool from_other = !sameLane(fa, *tr[a].second);
        const bool into_ego = std::abs(tr[b].second->d - fb.ego.d) < 0.5 * w_;
        const double z = ahead(fb, *tr[b].second);
        if (from_other && into_ego && z > 0 && z < r_.cut_in_range) {
          LabelledEvent le = make(event_type::kCutIn, tr[a].first, tr[b].first);
          addActor(le, index);
          le.cause = "vehicle";
          ev.push_back(le);
        }
      }
    }
  }

  // The nearest vehicle ahead in the ego's lane at frame i, or nullptr.
  const ObjectState* lead(std::size_t i) const {
    const ObjectState* best = nullptr;
    for (const ObjectState& o : f_[i].objects)
      if (isVehicle(o) && !o.oncoming && sameLane(f_[i], o) && ahead(f_[i], o) > 0 &&
          (!best || ahead(f_[i], o) < ahead(f_[i], *best)))
        best = &o;
    return best;
  }

  void tailgating(std::vector<LabelledEvent>& ev) const {
    auto close = [&](std::size_t i) {
      const ObjectState* l = lead(i);
      const double v = f_[i].ego.speed;
      return l && v >= r_.tailgate_min_speed && gap(f_[i], *l) / v < r_.tailgate_headway;
    };
    for (auto [a, b] : runs(f_.size(), close)) {
      if (f_[b].t - f_[a].t + 1.0 / fps_ < r_.tailgate_duration) continue;
      LabelledEvent le = make(event_type::kTailgating, a, b);
      addActor(le, lead(a)->index);
      le.cause = "vehicle";
      ev.push_back(le);
    }
  }

  // Time to collision with what is in the ego's path at frame i (vehicle in its
  // lane or pedestrian in its path), or infinity.
  double ttc(std::size_t i, int* who) const {
    double best = INFINITY;
    const FrameState& f = f_[i];
    for (const ObjectState& o : f.objects) {
      const bool in_path = isVehicle(o) ? sameLane(f, o) && !o.oncoming
                                        : std::abs(o.d - f.ego.d) < 0.5 * w_;
      if (!in_path || ahead(f, o) <= 0) continue;
      const double g = gap(f, o);
      // Closing speed along the road.
      const double heading = f.ego.pose.heading;
      const double v_obj = o.vx * std::sin(heading) + o.vz * std::cos(heading);
      const double closing = f.ego.speed - v_obj;
      if (closing <= 0.1) continue;
      const double t = std::max(0.0, g) / closing;
      if (t < best) {
        best = t;
        if (who) *who = o.index;
      }
    }
    return best;
  }

  void nearCollisions(std::vector<LabelledEvent>& ev) const {
    for (auto [a, b] : runs(f_.size(), [&](std::size_t i) { return ttc(i, nullptr) < r_.near_collision_ttc; })) {
      if (f_[b].t - f_[a].t + 1.0 / fps_ < r_.near_collision_duration) continue;
      int who = -1;
      ttc(a, &who);
      LabelledEvent le = make(event_type::kNearCollision, a, b);
      if (who >= 0) {
        addActor(le, who);
        const ObjectState* o = findObject(f_[a], who);
        le.cause = o && !isVehicle(*o) ? "pedestrian" : "vehicle";
      }
      ev.push_back(le);
    }
  }

  const ChapterTrajectory& c_;
  const std::vector<FrameState>& f_;
  EventRules r_;
  double w_;
  double fps_ = 30;
  std::map<int, std::string> ids_;
};

}  // namespace

std::vector<LabelledEvent> labelEvents(const ChapterTrajectory& chapter, const EventRules& rules) {
  if (chapter.frames.empty()) return {};
  return Labeller(chapter, rules).all();
}

}  // namespace ppd::sim
