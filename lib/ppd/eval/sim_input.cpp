#include "ppd/eval/sim_input.hpp"

#include "ppd/sim/labels.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace ppd::ev {

namespace {

using sim::ActorKind;
using sim::FrameState;
using sim::ObjectState;

// Gaussian numbers from the simulator's portable generator (Box-Muller).
class Gauss {
 public:
  explicit Gauss(uint64_t seed) : r_(seed) {}
  double operator()() {
    const double u = std::max(1e-12, r_.uniform(0, 1)), v = r_.uniform(0, 1);
    return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
  }
  double uniform() { return r_.uniform(0, 1); }

 private:
  sim::Random r_;
};

// Unit-variance noise correlated over `tau` seconds.
struct Ar1 {
  double v = 0;
  double step(Gauss& g, double dt, double tau) {
    const double a = tau > 0 ? std::exp(-dt / tau) : 0.0;
    v = a * v + std::sqrt(1 - a * a) * g();
    return v;
  }
};

// The sub-events' operational definitions, from the true motion. Thresholds
// are those of the events they serve (EventRules, docs/events.md).
class Truth {
 public:
  Truth(const sim::EventRules& r, double lane_width) : r_(r), w_(lane_width) {}

  void ego(const FrameState& f, std::vector<uint8_t>& t) const {
    const auto& e = f.ego;
    set(t, "accelerating", e.accel_long >= r_.accelerating);
    set(t, "decelerating", e.accel_long <= -r_.braking);
    set(t, "stopped", e.speed < r_.long_stop_speed);
    set(t, "hard-braking", e.accel_long <= -r_.sudden_stop_peak);
    set(t, "hard-accelerating", e.accel_long >= r_.sudden_accel_peak);
    set(t, "turning-left", e.yaw_rate < -kTurning);
    set(t, "turning-right", e.yaw_rate > kTurning);
  }

  void object(const FrameState& f, const ObjectState& o, double lateral_rate, const ObjectState* lead,
              std::vector<uint8_t>& t) const {
    const auto& e = f.ego;
    const bool vehicle = o.kind != ActorKind::Pedestrian;
    const double ahead = o.s - e.s, dd = o.d - e.d;
    const bool same_dir = vehicle && !o.oncoming;
    const bool same_lane = same_dir && std::abs(dd) < 0.5 * w_;
    const bool adjacent = same_dir && std::abs(dd) >= 0.5 * w_ && std::abs(dd) <= 1.5 * w_;
    // Passes count in the next lane or the one beyond, as the events do.
    const bool beside = same_dir && std::abs(dd) >= 0.5 * w_ && std::abs(dd) <= r_.pass_lanes * w_;
    const double v_obj = o.vx * std::sin(e.pose.heading) + o.vz * std::cos(e.pose.heading);
    const double rel = v_obj - e.speed;
    const double gap = ahead - 0.5 * o.length - r_.ego_front;
    set(t, "passing-car", beside && rel < -kRelative && ahead > -r_.pass_near && ahead < r_.pass_far);
    set(t, "passed-by-car", beside && rel > kRelative && ahead > -r_.pass_near && ahead < r_.pass_far);
    set(t, "in-front-of-car", same_dir && std::abs(dd) <= 1.5 * w_ && ahead < -2.0 && ahead > -20.0);
    set(t, "behind-car", same_lane && ahead > 0 && ahead < r_.cause_vehicle_range);
    set(t, "side-by-side", adjacent && std::abs(ahead) < r_.pass_near);
    set(t, "pedestrian-in-front",
        !vehicle && std::abs(dd) < r_.path_half_width && ahead > 0 && ahead < r_.cause_pedestrian_range);
    set(t, "close-following", lead == &o && e.speed >= r_.tailgate_min_speed && gap / e.speed < r_.tailgate_headway);
    const bool in_path = vehicle ? same_lane : std::abs(dd) < 0.5 * w_;
    const double closing = e.speed - v_obj;
    set(t, "closing-fast", in_path && ahead > 0 && closing > 0.1 &&
                               std::max(0.0, gap) / closing < r_.near_collision_ttc);
    set(t, "moving-into-lane", same_dir && !same_lane && ahead > 0 && ahead < r_.cut_in_range &&
                                   std::abs(lateral_rate) > r_.lateral_motion && dd * lateral_rate < 0);
  }

  const ObjectState* lead(const FrameState& f) const {
    const ObjectState* best = nullptr;
    for (const ObjectState& o : f.objects) {
      const double ahead = o.s - f.ego.s;
      if (o.kind == ActorKind::Pedestrian || o.oncoming || std::abs(o.d - f.ego.d) >= 0.5 * w_ || ahead <= 0)
        continue;
      if (!best || ahead < best->s - f.ego.s) best = &o;
    }
    return best;
  }

 private:
  static constexpr double kTurning = 0.2;   // rad/s: a turn, not a bend
  static constexpr double kRelative = 0.5;  // m/s: one car gaining on the other
  static void set(std::vector<uint8_t>& t, const char* name, bool v) { t[std::size_t(subEventIndex(name))] = v; }
  sim::EventRules r_;
  double w_;
};

struct TrackSim {
  int seen = 0;             // consecutive visible frames
  bool alive = false;
  bool coasting = false;    // out of view, predicted
  double last_visible = -1e9;
  double x = 0, z = 0, vx = 0, vz = 0;  // what was last reported
  double bias = 0;
  Ar1 nvx, nvz;
};

}  // namespace

ObservedClip observe(sim::Drive& drive, const NoiseModel& nm, uint64_t seed, const std::string& id) {
  ObservedClip out;
  out.id = id;
  Gauss g(seed ^ 0x5eed0f00d5ull);
  const double dt = 1.0 / drive.fps();
  const double tan_half = std::tan(0.5 * drive.camera().hfov_deg * M_PI / 180.0);
  const double scale = 1.0 + (nm.enabled ? nm.speed_scale * g() : 0.0);
  const sim::EventRules rules;
  std::map<int, TrackSim> tracks;
  std::map<int, double> prev_d;
  Ar1 n_speed, n_accel;
  bool standing = false;  // the odometry's deadband, see NoiseModel
  double catch_up_left = 0, last_speed = 0;
  double yaw = 0, x = 0, z = 0;
  const std::size_t nvoc = vocabulary().size();

  for (long long n = 0; n < drive.frameCount(); n++) {
    const FrameState& f = drive.frame(n);
    const sim::EgoState& e = f.ego;
    const Truth truth(rules, drive.road().spec().lane_width);
    FrameObs o;
    o.index = n;
    o.t = f.t;
    const double ns = nm.enabled ? n_speed.step(g, dt, nm.ego_correlation) : 0.0;
    const double na = nm.enabled ? n_accel.step(g, dt, nm.ego_correlation) : 0.0;
    o.speed = std::max(0.0, e.speed * scale + (nm.speed_sigma + nm.speed_per_mps * e.speed) * ns);
    o.accel = e.accel_long + nm.accel_sigma * na;
    if (nm.enabled) {
      if (e.speed < 0.05) standing = true;
      if (standing && e.speed < nm.deadband_speed) {
        o.speed = o.accel = 0;  // reads as standing still
        catch_up_left = nm.catch_up;
      } else if (standing) {
        // Catching up: the speed closes the gap in catch_up, the acceleration
        // is that slope.
        const double gap = o.speed - last_speed;
        const double k = std::min(1.0, dt / std::max(catch_up_left, dt));
        o.speed = last_speed + k * gap;
        o.accel = std::max(o.accel, k * gap / dt);
        catch_up_left -= dt;
        if (catch_up_left <= 0) standing = false;
      }
      last_speed = o.speed;
    }
    o.yaw_rate = e.yaw_rate + (nm.enabled ? nm.yaw_rate_sigma * g() : 0.0);
    if (n == 0) {
      yaw = e.pose.heading;
      x = e.pose.x;
      z = e.pose.z;
    } else {  // dead reckoning from the measured speed and yaw rate, as odometry drifts
      yaw += o.yaw_rate * dt;
      x += o.speed * std::sin(yaw) * dt;
      z += o.speed * std::cos(yaw) * dt;
    }
    if (!nm.enabled) {
      yaw = e.pose.heading;
      x = e.pose.x;
      z = e.pose.z;
    }
    o.yaw = yaw;
    o.x = x;
    o.z = z;

    FrameTruth ft;
    ft.ego.assign(nvoc, 0);
    truth.ego(f, ft.ego);
    const ObjectState* lead = truth.lead(f);
    const double h = e.pose.heading;
    const double fx = std::sin(h), fz = std::cos(h), rx = std::cos(h), rz = -std::sin(h);
    for (const ObjectState& ob : f.objects) {
      const uint64_t tid = uint64_t(ob.index) + 1;
      const auto pd = prev_d.find(ob.index);
      const double lateral_rate = pd == prev_d.end() ? 0.0 : (ob.d - pd->second) / dt;
      prev_d[ob.index] = ob.d;
      std::vector<uint8_t>& tt = ft.tracks[tid];
      tt.assign(nvoc, 0);
      truth.object(f, ob, lateral_rate, lead, tt);

      // What the camera and tracker make of it.
      const bool ped = ob.kind == ActorKind::Pedestrian;
      const double dx = ob.pose.x - e.pose.x, dz = ob.pose.z - e.pose.z;
      const double X = dx * rx + dz * rz;
      const double Z = dx * fx + dz * fz - (ped ? 0.0 : 0.5 * ob.length);  // near face of a car ahead
      const double rvx = (ob.vx - e.speed * fx) * rx + (ob.vz - e.speed * fz) * rz;
      const double rvz = (ob.vx - e.speed * fx) * fx + (ob.vz - e.speed * fz) * fz;
      const bool visible = Z > nm.min_forward && Z < (ped ? nm.pedestrian_range : nm.vehicle_range) &&
                           std::abs(X) - 0.5 * ob.width < Z * tan_half;
      TrackSim& ts = tracks[ob.index];
      bool report = false;
      if (visible) {
        ts.seen++;
        if (!ts.alive && ts.seen >= nm.confirm_frames) {
          ts.alive = true;
          ts.bias = nm.enabled ? nm.range_bias * g() : 0.0;
        }
        if (ts.alive) {
          ts.coasting = false;
          ts.last_visible = f.t;
          const double r = std::hypot(X, Z);
          const double s = nm.enabled ? 1.0 : 0.0;
          ts.x = X + s * (nm.lateral_sigma + nm.lateral_per_m * r) * g();
          ts.z = Z * (1 + ts.bias) + s * (nm.forward_sigma + nm.forward_per_m * r) * g();
          const double sv = s * (nm.velocity_sigma + nm.velocity_per_m * r);
          ts.vx = rvx + sv * ts.nvx.step(g, dt, nm.velocity_correlation);
          ts.vz = rvz + sv * ts.nvz.step(g, dt, nm.velocity_correlation);
          report = !(nm.enabled && g.uniform() < nm.miss_rate);
        }
      } else {
        ts.seen = 0;
        if (ts.alive && f.t - ts.last_visible <= nm.coast) {
          ts.x += ts.vx * dt;  // lost: the tracker predicts at constant relative velocity
          ts.z += ts.vz * dt;
          ts.coasting = true;
          report = true;
        } else {
          ts.alive = false;
        }
      }
      if (!report) continue;
      TrackObs t;
      t.id = tid;
      t.cls = ped ? ObjectClass::Pedestrian : ObjectClass::Vehicle;
      t.x = ts.x;
      t.z = ts.z;
      t.vx = ts.vx;
      t.vz = ts.vz;
      t.predicted = ts.coasting;
      t.world_x = o.x + ts.z * std::sin(o.yaw) + ts.x * std::cos(o.yaw);
      t.world_z = o.z + ts.z * std::cos(o.yaw) - ts.x * std::sin(o.yaw);
      o.tracks.push_back(t);
    }
    out.frames.push_back(std::move(o));
    out.truth.push_back(std::move(ft));
  }
  out.events = drive.events();
  for (const sim::LabelledEvent& ev : out.events) out.labels.push_back({ev.type, ev.t_start, ev.t_end});
  return out;
}

ObservedClip observeScenario(const std::string& file, uint64_t seed, const NoiseModel& noise, double fps) {
  sim::Drive drive({sim::Scenario::load(file, seed)});
  drive.setFps(fps);
  const std::string name = std::filesystem::path(file).stem().string();
  return observe(drive, noise, seed * 7919 + std::hash<std::string>()(name), name + "#" + std::to_string(seed));
}

void learnSubEvents(SubEventModel& model, const ObservedClip& clip) {
  const int64_t first = clip.frames.empty() ? 0 : clip.frames.front().index;
  SubEventDetector d(&model, [&](int type, uint64_t actor, int64_t centre, const std::vector<double>& f) {
    const FrameTruth& t = clip.truth[std::size_t(centre - first)];
    bool label = false;
    if (!actor) {
      label = t.ego[std::size_t(type)] != 0;
    } else if (auto it = t.tracks.find(actor); it != t.tracks.end()) {
      label = it->second[std::size_t(type)] != 0;
    }
    model.classifiers[std::size_t(type)].add(f, label);
  });
  for (const FrameObs& f : clip.frames) d.push(f);
}

Clip toClip(const SubEventModel& model, const ObservedClip& clip) {
  Clip c;
  c.id = clip.id;
  c.intervals = detectSubEvents(model, clip.frames);
  c.labels = clip.labels;
  for (const FrameObs& f : clip.frames) c.world.push(f);
  return c;
}

}  // namespace ppd::ev
