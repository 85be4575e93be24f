#include "ppd/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace ppd::sim {

// ---- Road ------------------------------------------------------------------

namespace {

Pose2 advance(const Pose2& p, double curvature, double u) {
  Pose2 q;
  if (std::abs(curvature) < 1e-12) {
    q.x = p.x + u * std::sin(p.heading);
    q.z = p.z + u * std::cos(p.heading);
    q.heading = p.heading;
  } else {
    q.heading = p.heading + curvature * u;
    q.x = p.x + (std::cos(p.heading) - std::cos(q.heading)) / curvature;
    q.z = p.z + (std::sin(q.heading) - std::sin(p.heading)) / curvature;
  }
  return q;
}

}  // namespace

void Road::addPiece(double s0, double length, double curvature, const Pose2& start) {
  pieces_.push_back({s0, length, curvature, start, std::sin(start.heading), std::cos(start.heading)});
}

Road::Road(const RoadSpec& spec, const Pose2& origin) : spec_(spec) {
  Pose2 p = origin;
  double s = 0;
  for (const RoadSegment& seg : spec.segments) {
    addPiece(s, seg.length, seg.curvature, p);
    p = advance(p, seg.curvature, seg.length);
    s += seg.length;
  }
  addPiece(s, std::numeric_limits<double>::infinity(), 0.0, p);
}

const Road::Piece& Road::pieceAt(double s) const {
  // Few pieces: a linear scan from the end is fastest for the usual s.
  for (std::size_t i = pieces_.size(); i-- > 0;)
    if (s >= pieces_[i].s0) return pieces_[i];
  return pieces_.front();  // before the start: the first piece, extended back
}

Pose2 Road::centre(double s) const {
  if (pieces_.empty()) return advance(Pose2{}, 0, s);
  const Piece& p = pieceAt(s);
  const double u = s - p.s0;
  // Before the road's start it goes on straight backwards.
  if (u < 0) return advance(p.start, 0, u);
  return advance(p.start, p.curvature, u);
}

double Road::curvature(double s) const {
  if (pieces_.empty()) return 0;
  const Piece& p = pieceAt(s);
  return s < p.s0 ? 0 : p.curvature;
}

Pose2 Road::at(double s, double d) const {
  Pose2 c = centre(s);
  c.x += d * std::cos(c.heading);
  c.z -= d * std::sin(c.heading);
  return c;
}

double Road::laneOffset(int lane) const {
  const double w = spec_.lane_width;
  if (lane >= 0) return (spec_.lanes - lane - 0.5) * w;
  return (lane + 0.5) * w;
}

double Road::leftKerb() const { return -spec_.oncoming_lanes * spec_.lane_width; }
double Road::rightKerb() const { return spec_.lanes * spec_.lane_width; }

void Road::project(double x, double z, double s_hint, double window, double& s_out,
                   double& d_out) const {
  double best = INFINITY;
  s_out = s_hint;
  d_out = 0;
  auto consider = [&](double s, double d, double s_lo, double s_hi) {
    // Outside its piece, a candidate is only good as a fallback.
    const double out = s < s_lo ? s_lo - s : s > s_hi ? s - s_hi : 0.0;
    const double cost = std::abs(d) + 10.0 * out;
    if (cost < best) {
      best = cost;
      s_out = s;
      d_out = d;
    }
  };
  for (std::size_t i = 0; i < pieces_.size(); i++) {
    const Piece& p = pieces_[i];
    const double lo = i == 0 ? -INFINITY : p.s0;
    const double hi = p.s0 + p.length;
    if (hi < s_hint - window || lo > s_hint + window) continue;
    const double sh = p.sin_h, ch = p.cos_h;
    const double rx = x - p.start.x, rz = z - p.start.z;
    if (std::abs(p.curvature) < 1e-12) {
      // Along the heading and to its right.
      consider(p.s0 + rx * sh + rz * ch, rx * ch - rz * sh, lo, hi);
    } else {
      // Centre of the arc: 1/k to the right of the start (left when k < 0).
      const double k = p.curvature;
      const double cx = p.start.x + ch / k, cz = p.start.z - sh / k;
      const double px = x - cx, pz = z - cz;
      const double dist = std::hypot(px, pz);
      // Angle swept from the start's radius to the point's, in the heading's sense.
      const double r0x = -ch / k, r0z = sh / k;
      double ang = std::atan2(r0x * pz - r0z * px, r0x * px + r0z * pz);
      ang = -ang;  // headings grow clockwise seen from above (towards +x)
      if (k < 0) ang = -ang;
      double u = ang / std::abs(k);
      if (u < -1e-9) u += 2 * M_PI / std::abs(k);  // the full circle wraps
      const double d = 1.0 / k - (k > 0 ? 1.0 : -1.0) * dist;
      consider(p.s0 + u, d, p.s0, hi);
    }
  }
}

Road Road::continuedWith(double s, const RoadSpec& next) const {
  Road r;
  r.spec_ = next;
  for (const Piece& p : pieces_) {
    if (p.s0 >= s) break;
    Piece q = p;
    q.length = std::min(p.length, s - p.s0);
    r.pieces_.push_back(q);
  }
  Pose2 pose = centre(s);
  double s0 = s;
  for (const RoadSegment& seg : next.segments) {
    r.addPiece(s0, seg.length, seg.curvature, pose);
    pose = advance(pose, seg.curvature, seg.length);
    s0 += seg.length;
  }
  r.addPiece(s0, std::numeric_limits<double>::infinity(), 0.0, pose);
  return r;
}

// ---- Agents ------------------------------------------------------------------

namespace {

constexpr int kSubsteps = 10;  // simulation steps per frame

struct Agent {
  bool is_ego = false;
  const ActorSpec* spec = nullptr;  // null for the ego
  const std::vector<Action>* plan = nullptr;
  int index = 0;
  bool spawned = false;
  double spawn_time = 0;
  double s = 0, d = 0, v = 0, a = 0, d_dot = 0;
  double dir = 1;  // +1 with the road, -1 oncoming
  std::size_t step = 0;
  bool step_started = false;
  double step_t0 = 0, d0 = 0, d1 = 0;
  bool stopped_timer = false;
  double walk_phase = 0;
  double prev_heading = 0;
  bool has_prev_heading = false;
  double yaw_rate = 0;
  double distance = 0;
};

// A chapter entered at a speed other than its scenario's opens with a lead-in
// (see LeadIn): the ego eases to that speed at this rate.
constexpr double kEaseRate = 1.5;  // m/s²

// One simulation step of the lead-in's ease: the acceleration for it.
double easeAcceleration(double v, double target, double dt) {
  return std::clamp((target - v) / dt, -kEaseRate, kEaseRate);
}

class World {
 public:
  World(const Scenario& sc, const Road& road, double ego_s, double ego_speed, double lead_in)
      : sc_(sc), road_(road), lead_in_(lead_in) {
    ego_.is_ego = true;
    ego_.s = ego_s;
    ego_.d = road.laneOffset(sc.ego.lane);
    ego_.plan = &sc.ego.plan;
    ego_.v = lead_in > 0 ? ego_speed : sc.ego.speed;
    for (const ActorSpec& a : sc.actors) {
      Agent ag;
      ag.spec = &a;
      ag.plan = &a.plan;
      ag.spawn_time = a.spawn_time;
      ag.v = a.speed;
      actors_.push_back(ag);
    }
  }

  void spawn(Agent& ag) {
    const ActorSpec& a = *ag.spec;
    ag.spawned = true;
    ag.s = ego_.s + a.ahead;
    if (a.kind == ActorKind::Pedestrian) {
      const double kerb = a.right_side ? road_.rightKerb() : road_.leftKerb();
      ag.d = kerb + (a.right_side ? 1 : -1) * a.kerb_offset;
      ag.dir = 1;
    } else {
      ag.d = road_.laneOffset(a.lane);
      ag.dir = a.lane < 0 ? -1 : 1;
    }
  }

  const Agent* find(const std::string& id) const {
    for (const Agent& a : actors_)
      if (a.spec->id == id) return a.spawned ? &a : nullptr;
    return nullptr;
  }

  bool triggered(const Agent& ag, const Trigger& tr, double t) const {
    switch (tr.kind) {
      case Trigger::Kind::Immediately: return true;
      case Trigger::Kind::AtTime: return t >= tr.value;
      case Trigger::Kind::EgoWithin: return std::abs(ego_.s - ag.s) <= tr.value;
      case Trigger::Kind::ActorWithin: {
        const Agent* o = find(tr.actor);
        return o && std::abs(o->s - ag.s) <= tr.value;
      }
    }
    return false;
  }

  // One step of an agent's plan: sets a (and lateral motion) for this step.
  void control(Agent& ag, double t, double dt) {
    ag.a = 0;
    ag.d_dot = 0;
    double s_dot_extra = 0;
    for (;;) {
      if (ag.step >= ag.plan->size()) return;  // plan done: hold speed
      const Action& act = (*ag.plan)[ag.step];
      if (!ag.step_started) {
        if (!triggered(ag, act.trigger, t)) return;  // waiting: hold speed
        ag.step_started = true;
        ag.step_t0 = t;
        ag.stopped_timer = false;
        ag.d0 = ag.d;
        ag.d1 = ag.d + act.lanes * sc_.road.lane_width;
      }
      const double el = t - ag.step_t0;
      bool done = false;
      switch (act.kind) {
        case Action::Kind::Cruise:
          done = el >= act.duration;
          break;
        case Action::Kind::Accelerate:
          if (ag.v >= act.speed - 1e-9) done = true;
          else ag.a = std::min(act.rate, (act.speed - ag.v) / dt);
          break;
        case Action::Kind::Brake:
          if (ag.v <= act.speed + 1e-9) done = true;
          else ag.a = -std::min(act.rate, (ag.v - act.speed) / dt);
          break;
        case Action::Kind::Stop:
          if (!ag.stopped_timer && ag.v > 1e-9) {
            ag.a = -std::min(act.rate, ag.v / dt);
          } else {
            if (!ag.stopped_timer) {
              ag.stopped_timer = true;
              ag.step_t0 = t;
            }
            ag.v = 0;
            done = t - ag.step_t0 >= act.duration;
          }
          break;
        case Action::Kind::LaneChange: {
          const double tau = std::min(1.0, el / act.duration);
          const double next = std::min(1.0, (el + dt) / act.duration);
          auto profile = [](double x) { return 0.5 * (1 - std::cos(M_PI * x)); };
          ag.d_dot = (ag.d1 - ag.d0) * (profile(next) - profile(tau)) / dt;
          done = tau >= 1.0;
          break;
        }
        case Action::Kind::Walk:
          if (act.cross) {
            // Across to the far sidewalk's walking line.
            const double target = ag.d0 > 0 ? road_.leftKerb() - ag.spec->kerb_offset
                                             : road_.rightKerb() + ag.spec->kerb_offset;
            const double sign = target > ag.d ? 1 : -1;
            if (std::abs(target - ag.d) < 1e-6) {
              done = true;
            } else {
              ag.d_dot = sign * std::min(act.speed, std::abs(target - ag.d) / dt);
            }
          } else {
            s_dot_extra = act.direction * act.speed;
            done = el >= act.duration;
          }
          break;
        case Action::Kind::Stand:
          done = el >= act.duration;
          break;
      }
      if (!done) break;
      ag.step++;
      ag.step_started = false;
      ag.a = 0;
      ag.d_dot = 0;
      s_dot_extra = 0;
    }
    if (ag.spec && ag.spec->kind == ActorKind::Pedestrian) ag.v = s_dot_extra;
  }

  void ease(double dt) {
    ego_.a = easeAcceleration(ego_.v, sc_.ego.speed, dt);
    ego_.d_dot = 0;
  }

  void integrate(Agent& ag, double dt) {
    const bool ped = ag.spec && ag.spec->kind == ActorKind::Pedestrian;
    double v0 = ag.v, v1 = ag.v;
    if (!ped) {
      v1 = std::max(0.0, v0 + ag.a * dt);
      ag.v = v1;
    }
    const double along = 0.5 * (v0 + v1) * dt;  // along its lane
    const double kappa = road_.curvature(ag.s);
    const double scale = 1.0 - kappa * ag.d;  // lane length per centreline length
    ag.s += ag.dir * along / (scale > 0.2 ? scale : 0.2);
    ag.d += ag.d_dot * dt;
    ag.distance += std::hypot(along, ag.d_dot * dt);
    if (ped) {
      const double pace = std::hypot(ag.v, ag.d_dot);
      ag.walk_phase = std::fmod(ag.walk_phase + pace * dt * 2 * M_PI / 1.4, 2 * M_PI);
    }
  }

  // World pose and velocity of an agent.
  void pose(const Agent& ag, Pose2& p, double& vx, double& vz) const {
    p = road_.at(ag.s, ag.d);
    const double ds_dt = ag.dir * ag.v;
    const double h = p.heading;
    // Velocity: along the road direction plus the lateral motion (right normal).
    vx = ds_dt * std::sin(h) + ag.d_dot * std::cos(h);
    vz = ds_dt * std::cos(h) - ag.d_dot * std::sin(h);
    if (std::hypot(vx, vz) > 1e-6) p.heading = std::atan2(vx, vz);
    else if (ag.dir < 0) p.heading = h + M_PI;
  }

  // One step at chapter time t; the scenario's own clock starts after the lead-in.
  void step(double t, double dt) {
    const double ts = t - lead_in_;
    if (ts < -1e-9) {
      ease(dt);
    } else {
      for (Agent& a : actors_)
        if (!a.spawned && ts >= a.spawn_time - 1e-9) spawn(a);
      control(ego_, ts, dt);
      for (Agent& a : actors_)
        if (a.spawned) control(a, ts, dt);
    }
    integrate(ego_, dt);
    for (Agent& a : actors_)
      if (a.spawned) integrate(a, dt);
    // Ego yaw rate from its heading change.
    Pose2 p;
    double vx, vz;
    pose(ego_, p, vx, vz);
    if (ego_.has_prev_heading) {
      double dh = p.heading - ego_.prev_heading;
      dh = std::remainder(dh, 2 * M_PI);
      ego_.yaw_rate = dh / dt;
    }
    ego_.prev_heading = p.heading;
    ego_.has_prev_heading = true;
  }

  FrameState snapshot(double t) const {
    FrameState f;
    f.t = t;
    EgoState& e = f.ego;
    double vx, vz;
    pose(ego_, e.pose, vx, vz);
    e.s = ego_.s;
    e.d = ego_.d;
    e.speed = std::hypot(vx, vz);
    e.accel_long = ego_.a;
    e.yaw_rate = ego_.yaw_rate;
    e.accel_lat = e.speed * ego_.yaw_rate;
    e.distance = ego_.distance;
    e.lane = int(std::lround(sc_.road.lanes - 0.5 - ego_.d / sc_.road.lane_width));
    for (std::size_t i = 0; i < actors_.size(); i++) {
      const Agent& a = actors_[i];
      if (!a.spawned) continue;
      const ActorSpec& sp = *a.spec;
      ObjectState o;
      o.index = a.index;
      o.id = sp.id;
      o.kind = sp.kind;
      o.length = sp.length;
      o.width = sp.width;
      o.height = sp.height;
      o.colour = sp.colour;
      o.texture = sp.texture;
      o.s = a.s;
      o.d = a.d;
      o.oncoming = a.dir < 0;
      pose(a, o.pose, o.vx, o.vz);
      o.speed = std::hypot(o.vx, o.vz);
      o.walk_phase = a.walk_phase;
      if (sp.kind == ActorKind::Pedestrian && o.speed < 1e-6) o.pose.heading = road_.centre(a.s).heading;
      f.objects.push_back(o);
    }
    return f;
  }

  std::vector<Agent>& actors() { return actors_; }

 private:
  const Scenario& sc_;
  const Road& road_;
  double lead_in_;  // s
  Agent ego_;
  std::vector<Agent> actors_;
};

}  // namespace

LeadIn leadIn(const Scenario& sc, double entry_speed, double fps) {
  LeadIn li;
  if (entry_speed < 0 || std::abs(entry_speed - sc.ego.speed) <= 0.05) return li;
  li.frames = (long long)std::ceil(std::abs(entry_speed - sc.ego.speed) / kEaseRate * fps - 1e-9);
  // The ego's motion over it, integrated as World does on a straight.
  const double dt = 1.0 / (fps * kSubsteps);
  double v = entry_speed;
  for (long long i = 0; i < li.frames * kSubsteps; i++) {
    const double v1 = std::max(0.0, v + easeAcceleration(v, sc.ego.speed, dt) * dt);
    li.distance += 0.5 * (v + v1) * dt;
    v = v1;
  }
  return li;
}

ChapterTrajectory simulateChapter(const Scenario& sc, const Road& road, double fps,
                                  const ChapterStart& start) {
  ChapterTrajectory out;
  out.road = road;
  out.t0 = start.t0;
  const long long lead_in = leadIn(sc, start.ego_speed, fps).frames;
  World world(sc, out.road, start.ego_s, start.ego_speed, double(lead_in) / fps);
  int k = start.first_object;
  for (Agent& a : world.actors()) a.index = k++;
  const long long n = lead_in + std::max<long long>(1, std::llround(sc.duration * fps));
  const double dt = 1.0 / (fps * kSubsteps);
  out.frames.reserve(std::size_t(n));
  double t = 0;
  for (long long i = 0; i < n; i++) {
    // Agents spawning at the scenario's start exist in its first frame.
    if (i == lead_in)
      for (Agent& a : world.actors())
        if (a.spawn_time <= 0) world.spawn(a);
    FrameState f = world.snapshot(t);
    f.index = start.first_frame + i;
    f.t = start.t0 + double(i) / fps;
    f.ego.distance += start.ego_distance;
    out.frames.push_back(std::move(f));
    for (int sub = 0; sub < kSubsteps; sub++) {
      world.step(t, dt);
      t = double(i) / fps + double(sub + 1) * dt;
    }
    t = double(i + 1) / fps;
  }
  out.next_ego = world.snapshot(t).ego;
  out.next_ego.distance += start.ego_distance;
  return out;
}

}  // namespace ppd::sim
