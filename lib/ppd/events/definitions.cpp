#include "ppd/events/definitions.hpp"

#include "ppd/events/recogniser.hpp"
#include "ppd/vocabulary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace ppd::ev {

void WorldHistory::push(const FrameObs& f) {
  if (!seen_) first_t_ = f.t;
  seen_ = true;
  last_t_ = f.t;
  ego_.push_back({f.t, f.speed, f.accel});
  for (const TrackObs& o : f.tracks) {
    // A track without a road position yet is not seen in this frame.
    if (!std::isfinite(o.x) || !std::isfinite(o.z) || !std::isfinite(o.vx) || !std::isfinite(o.vz)) continue;
    const ActorSample a{f.t, o.x, o.z, o.vx, o.vz, f.speed, f.yaw_rate, o.predicted, o.matched, o.box_w, o.box_h};
    actors_[o.id].push_back(a);
    first_.try_emplace(o.id, a);
  }
}

void WorldHistory::forget(double before) {
  while (ego_.size() > 1 && ego_.front().t < before) ego_.pop_front();
  for (auto it = actors_.begin(); it != actors_.end();) {
    std::deque<ActorSample>& a = it->second;
    while (!a.empty() && a.front().t < before) a.pop_front();
    if (a.empty()) {
      first_.erase(it->first);
      it = actors_.erase(it);
    } else {
      ++it;
    }
  }
}

const std::deque<WorldHistory::ActorSample>* WorldHistory::actor(uint64_t id) const {
  const auto it = actors_.find(id);
  return it == actors_.end() ? nullptr : &it->second;
}

const WorldHistory::ActorSample* WorldHistory::firstSeen(uint64_t id) const {
  const auto it = first_.find(id);
  return it == first_.end() ? nullptr : &it->second;
}

const char* definitionFailureName(DefinitionFailure f) {
  switch (f) {
    case DefinitionFailure::Holds: return "holds";
    case DefinitionFailure::OutsideTheStream: return "outside the stream";
    case DefinitionFailure::ZeroLength: return "zero length";
    case DefinitionFailure::NoEgoMotion: return "no ego motion";
    case DefinitionFailure::BrakingTooSoft: return "peak deceleration below 0.4 g";
    case DefinitionFailure::NoStandstill: return "not below the stop speed within 3 s of the peak";
    case DefinitionFailure::NotStoppedLongEnough: return "not stopped for 15 s";
    case DefinitionFailure::AccelerationTooShort: return "not at 0.3 g for 1 s";
    case DefinitionFailure::NoActor: return "no actor track";
    case DefinitionFailure::NotSameDirection: return "actor not moving in the ego's direction";
    case DefinitionFailure::NotBeside: return "actor not in a lane beside the ego's";
    case DefinitionFailure::NotPassing: return "no pass: relative motion the wrong way";
    case DefinitionFailure::NeverNear: return "no pass: actor never near enough";
    case DefinitionFailure::NoSidewaysMotion: return "actor not moving sideways into the lane";
    case DefinitionFailure::NotEndingInLane: return "actor not in the ego's lane 0-30 m ahead at the end";
    case DefinitionFailure::NotStartingOutside: return "actor never outside the ego's lane";
    case DefinitionFailure::TimeToCollisionTooLong: return "measured time to collision not below 2 s for 0.2 s";
    case DefinitionFailure::NotUpright: return "actor's box not growing as an upright object's";
    case DefinitionFailure::HeadwayTooLong: return "headway not below 1 s for 3 s";
  }
  return "?";
}

namespace {

// The samples of `all` with time in [lo, hi], by index range.
template <class Sample>
std::pair<std::size_t, std::size_t> within(const std::deque<Sample>& all, double lo, double hi) {
  auto a = std::lower_bound(all.begin(), all.end(), lo, [](const Sample& s, double t) { return s.t < t; });
  auto b = std::upper_bound(a, all.end(), hi, [](double t, const Sample& s) { return t < s.t; });
  return {std::size_t(a - all.begin()), std::size_t(b - all.begin())};
}

// Mean of `value` over the samples within half of `window` of sample i, all
// of `all` (not only the interval's) taking part.
template <class Sample, class Value>
double smoothedAt(const std::deque<Sample>& all, std::size_t i, double window, Value value) {
  const double t = all[i].t;
  double sum = 0;
  int n = 0;
  for (std::size_t k = i; k < all.size() && all[k].t <= t + 0.5 * window; k++, n++) sum += value(all[k]);
  for (std::size_t k = i; k-- > 0 && all[k].t >= t - 0.5 * window; n++) sum += value(all[k]);
  return sum / n;
}

// The longest run of consecutive samples in [a, b) for which `ok(i)` holds,
// in seconds of whole frames: sample i stands for `frame(i)` seconds. A step
// longer than `max_step` (time the actor went unseen) breaks the run.
template <class Sample, class Ok, class Frame>
double longestRun(const std::deque<Sample>& all, std::size_t a, std::size_t b, double max_step, Ok ok, Frame frame) {
  double best = 0, run = 0;
  for (std::size_t i = a; i < b; i++) {
    if (!ok(i)) {
      run = 0;
      continue;
    }
    const bool continues = run > 0 && all[i].t - all[i - 1].t <= max_step;
    run = (continues ? run : 0.0) + frame(i);
    best = std::max(best, run);
  }
  return best;
}

// The same where each sample stands for the step to the next one, at most
// `max_step`.
template <class Sample, class Ok>
double longestRun(const std::deque<Sample>& all, std::size_t a, std::size_t b, double max_step, Ok ok) {
  return longestRun(all, a, b, max_step, ok, [&](std::size_t i) {
    const double step = i + 1 < all.size() ? all[i + 1].t - all[i].t : i > 0 ? all[i].t - all[i - 1].t : 0.0;
    return std::min(step, max_step);
  });
}

// The samples of [a, b) a detection was matched in and, while they are
// fewer than five, the last ones before it; all of [a, b) if there are none
// (a track without boxes). What the tracker coasts is its last estimate
// carried on, not a measurement: after a few missed frames it can be anything.
std::vector<const WorldHistory::ActorSample*> measuredSamples(const std::deque<WorldHistory::ActorSample>& t,
                                                             std::size_t a, std::size_t b) {
  constexpr std::size_t kBefore = 5;
  std::vector<const WorldHistory::ActorSample*> v;
  const auto measured = [](const WorldHistory::ActorSample& x) { return x.matched && !x.predicted; };
  for (std::size_t i = a; i < b; i++)
    if (measured(t[i])) v.push_back(&t[i]);
  for (std::size_t i = a; v.size() < kBefore && i-- > 0;)
    if (measured(t[i])) v.push_back(&t[i]);
  if (v.empty())
    for (std::size_t i = a; i < b; i++) v.push_back(&t[i]);
  return v;
}

template <class Value>
double medianOf(const std::vector<const WorldHistory::ActorSample*>& samples, Value value) {
  std::vector<double> v;
  v.reserve(samples.size());
  for (const WorldHistory::ActorSample* x : samples) v.push_back(value(*x));
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The actor's velocity over the ground, in the ego's axes: the relative one
// plus what the ego's own motion makes a standing point appear to do, which
// is (-ω z, -v + ω x) for yaw rate ω (positive right) and speed v.
double worldForward(const WorldHistory::ActorSample& a) { return a.vz + a.ego_speed - a.ego_yaw_rate * a.x; }
double worldSideways(const WorldHistory::ActorSample& a) { return a.vx + a.ego_yaw_rate * a.z; }

// How far the actor is from the ego's path, m. On a turn the path lies
// between the straight line ahead (the turn ends now) and the arc of the
// current curvature (it goes on): the larger of the two offsets, so that
// only what is in the path either way counts as in the ego's lane (KITTI 00's
// right turn sweeps parked cars across the straight-ahead corridor, and the
// arc of a turn that is ending runs into parked cars of the new street).
// Infinite beyond a quarter turn of the arc.
double offsetFromPath(const WorldHistory::ActorSample& a, const DefinitionSettings& s) {
  const double k = std::clamp(a.ego_yaw_rate / std::max(a.ego_speed, 1.0), -s.max_path_curvature, s.max_path_curvature);
  if (std::abs(k) < 1e-6) return std::abs(a.x);
  const double radius = 1.0 / std::abs(k);
  if (std::abs(a.z) >= radius) return std::numeric_limits<double>::infinity();
  const double bend = radius - std::sqrt(radius * radius - a.z * a.z);  // the arc's X at the actor's Z
  return std::max(std::abs(a.x), std::abs(a.x - (k > 0 ? bend : -bend)));
}

bool isSuddenStop(const std::string& e) {
  return e == event_type::kSuddenStop || e == event_type::kSuddenStopPedestrian ||
         e == event_type::kSuddenStopVehicle;
}

DefinitionFailure checkEgo(const Detection& d, const WorldHistory& w, const DefinitionSettings& s) {
  const EventRules& r = s.rules;
  const auto& ego = w.ego();
  const auto [a, b] = within(ego, d.start - s.margin, d.end + s.margin);
  if (a >= b) return DefinitionFailure::NoEgoMotion;
  auto accel = [&](std::size_t i) {
    return smoothedAt(ego, i, s.smoothing, [](const WorldHistory::EgoSample& x) { return x.accel; });
  };
  if (isSuddenStop(d.event)) {
    std::size_t peak = a;
    double lowest = std::numeric_limits<double>::infinity();
    for (std::size_t i = a; i < b; i++)
      if (const double v = accel(i); v < lowest) {
        lowest = v;
        peak = i;
      }
    if (-lowest < r.sudden_stop_peak) return DefinitionFailure::BrakingTooSoft;
    for (std::size_t i = peak; i < ego.size() && ego[i].t <= ego[peak].t + r.sudden_stop_window; i++)
      if (ego[i].speed < r.stop_speed) return DefinitionFailure::Holds;
    return DefinitionFailure::NoStandstill;
  }
  if (d.event == event_type::kLongStopping) {
    const double run = longestRun(ego, a, b, s.max_unseen, [&](std::size_t i) { return ego[i].speed < r.long_stop_speed; });
    return run >= r.long_stop_duration ? DefinitionFailure::Holds : DefinitionFailure::NotStoppedLongEnough;
  }
  // sudden-acceleration
  const double run = longestRun(ego, a, b, s.max_unseen, [&](std::size_t i) { return accel(i) >= r.sudden_accel_peak; });
  return run >= r.sudden_accel_hold ? DefinitionFailure::Holds : DefinitionFailure::AccelerationTooShort;
}

// What the box of measured sample `i` of `m` (all measured) says of the
// actor: whether it has grown over the look-back as an upright object's does
// for the change of its range (DefinitionSettings::upright_*). Each end is
// the mean of the logs over the smoothing window, which spreads a detector's
// scale steps. Unknown without a box or when the range changed too little.
enum class Shape { Unknown, Upright, NotUpright };
Shape boxShape(const std::deque<WorldHistory::ActorSample>& m, std::size_t i, const DefinitionSettings& s) {
  using A = WorldHistory::ActorSample;
  auto boxed = [](const A& x) { return x.w > 0 && x.h > 0 && x.z > 0; };
  if (!boxed(m[i])) return Shape::Unknown;
  std::size_t j = i;
  while (j > 0 && m[j - 1].t >= m[i].t - s.upright_lookback && boxed(m[j - 1])) j--;
  // Mean of f over the samples of [j, i] within half the window of sample c.
  auto endMean = [&](std::size_t c, auto f) {
    double sum = 0;
    int n = 0;
    for (std::size_t k = j; k <= i; k++)
      if (std::abs(m[k].t - m[c].t) <= 0.5 * s.smoothing) {
        sum += f(m[k]);
        n++;
      }
    return sum / n;
  };
  auto lnZ = [](const A& x) { return std::log(x.z); };
  auto lnW = [](const A& x) { return std::log(x.w); };
  auto lnH = [](const A& x) { return std::log(x.h); };
  const double nearer = endMean(j, lnZ) - endMean(i, lnZ);
  if (nearer < s.upright_min_range) return Shape::Unknown;
  const double grow_w = endMean(i, lnW) - endMean(j, lnW);
  const double grow_h = endMean(i, lnH) - endMean(j, lnH);
  const bool upright = grow_w >= s.upright_growth_min * nearer && grow_w <= s.upright_growth_max * nearer &&
                       grow_h - grow_w <= (s.upright_growth_max - 1.0) * nearer;
  return upright ? Shape::Upright : Shape::NotUpright;
}

DefinitionFailure checkActor(const Detection& d, const WorldHistory& w, const DefinitionSettings& s) {
  const EventRules& r = s.rules;
  const std::deque<WorldHistory::ActorSample>* track = d.actors.empty() ? nullptr : w.actor(d.actors.front());
  if (!track) return DefinitionFailure::NoActor;
  const auto& t = *track;
  const auto [a, b] = within(t, d.start - s.margin, d.end + s.margin);
  if (a >= b) return DefinitionFailure::NoActor;
  const double half_lane = 0.5 * s.lane_width;
  using A = WorldHistory::ActorSample;

  if (d.event == event_type::kOvertake || d.event == event_type::kOvertaken || d.event == event_type::kCutIn) {
    // Over the ground, in the ego's axes: relative plus the ego's own
    // velocity, as measured (KITTI 00 with HOG: a box on a parked car, its
    // velocity spoilt over seven missed frames to 5.1 m/s our way and
    // coasted at that through the whole "overtake").
    const auto measured = measuredSamples(t, a, b);
    const double forward = medianOf(measured, worldForward);
    const double sideways = medianOf(measured, worldSideways);
    const double ego_speed = medianOf(measured, [](const A& x) { return x.ego_speed; });
    const double floor = std::max(s.same_direction_speed, s.same_direction_fraction * ego_speed);
    if (!(forward > floor && forward > std::abs(sideways))) return DefinitionFailure::NotSameDirection;
  }
  if (d.event == event_type::kOvertake || d.event == event_type::kOvertaken) {
    // Which lane it is in is for its measured frames to say: a track coasted
    // by the tracker drifts with its last sideways velocity (KITTI 06: a car
    // 9-10 m to the left, lost at the frame's side 18 m ahead, coasted 5 m
    // towards our lane over 2.5 s, and "overtaken" by nobody).
    const auto measured = measuredSamples(t, a, b);
    const double offset = medianOf(measured, [](const A& x) { return std::abs(x.x); });
    if (!(offset <= s.max_pass_lanes * s.lane_width)) return DefinitionFailure::NotBeside;
    const double closing = medianOf(measured, [](const A& x) { return x.vz; });
    const bool passing = d.event == event_type::kOvertake ? closing < 0 : closing > 0;
    if (!passing) return DefinitionFailure::NotPassing;
    // An overtake's car gets from 15 m ahead to 5 m behind, measured or as
    // the tracker coasts it out of view; an overtaken car from behind to 15 m
    // ahead, seen from when it enters the view beside us. Either comes
    // nearer than that (its near face: a car length of slack).
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = a; i < b; i++) nearest = std::min(nearest, t[i].z);
    const double near = d.event == event_type::kOvertake ? r.pass_near : r.pass_far;
    if (nearest < near) return DefinitionFailure::Holds;
    // Or an overtaken car comes into view beside us during the pass, nearer
    // than the camera can see a car in its lane plus the range's error.
    if (d.event == event_type::kOvertaken)
      if (const A* born = w.firstSeen(d.actors.front());
          born && born->t >= d.start - s.margin && born->t <= d.end + s.margin && born->z < s.pass_far_entering)
        return DefinitionFailure::Holds;
    return DefinitionFailure::NeverNear;
  }
  if (d.event == event_type::kCutIn) {
    const A& last = t[b - 1];
    const double last_offset = offsetFromPath(last, s);
    if (!(last_offset < half_lane && last.z >= 0 && last.z <= r.cut_in_range))
      return DefinitionFailure::NotEndingInLane;
    std::size_t outside = b;
    for (std::size_t i = a; i < b && outside == b; i++)
      if (offsetFromPath(t[i], s) >= half_lane) outside = i;
    if (outside == b) return DefinitionFailure::NotStartingOutside;
    // From the first moment outside to the end: sideways into the lane.
    const double dt = last.t - t[outside].t;
    const double inwards = dt > 0 ? (offsetFromPath(t[outside], s) - last_offset) / dt : 0.0;
    return inwards > r.lateral_motion ? DefinitionFailure::Holds : DefinitionFailure::NoSidewaysMotion;
  }
  // Near collision and tailgating: the bumper gap from the metric range of
  // the lead vehicle (or a pedestrian) in the ego's lane, as measured (not
  // the tracker's prediction: neither LOST nor a confirmed track's frames
  // without a detection) and not coming at us over the ground: the measured
  // frames alone, from the upright check's look-back on, the predicted ones
  // between them counting as unseen. Each measured frame stands for its own
  // frame's time (the step to the track's next sample).
  std::deque<A> m;
  std::vector<double> own;
  {
    const auto [ma, mb] = within(t, d.start - s.margin - s.upright_lookback, d.end + s.margin);
    for (std::size_t i = ma; i < mb; i++)
      if (!t[i].predicted && t[i].matched) {
        m.push_back(t[i]);
        const double step = i + 1 < t.size() ? t[i + 1].t - t[i].t : i > 0 ? t[i].t - t[i - 1].t : 0.0;
        own.push_back(std::min(step, s.max_unseen));
      }
  }
  auto frame = [&](std::size_t i) { return own[i]; };
  const auto [ia, ib] = within(m, d.start - s.margin, d.end + s.margin);
  auto mean = [&](std::size_t i, auto value) { return smoothedAt(m, i, s.smoothing, value); };
  auto gap = [&](std::size_t i) { return mean(i, [](const A& x) { return x.z; }) - r.ego_front; };
  auto closing = [&](std::size_t i) { return -mean(i, [](const A& x) { return x.vz; }); };
  auto leadInLane = [&](std::size_t i) {
    return mean(i, [&](const A& x) { return offsetFromPath(x, s); }) < half_lane &&
           closing(i) <= m[i].ego_speed + s.max_oncoming_speed;
  };
  if (d.event == event_type::kNearCollision) {
    auto ttcBelow = [&](std::size_t i) {
      const double c = closing(i);
      return leadInLane(i) && c > 0 && gap(i) < r.near_collision_ttc * c;
    };
    const double run = longestRun(m, ia, ib, s.max_unseen, ttcBelow, frame);
    if (run < r.near_collision_duration) return DefinitionFailure::TimeToCollisionTooLong;
    // The same run where no frame's box contradicts an upright object and
    // one confirms it (the first frames of a track cannot tell: its range
    // has not changed enough yet); a track without boxes is not judged.
    double best = 0, length = 0;
    bool upright = false, boxed = false;
    for (std::size_t i = ia; i < ib; i++) {
      const Shape shape = ttcBelow(i) ? boxShape(m, i, s) : Shape::NotUpright;
      const bool continues = length > 0 && m[i].t - m[i - 1].t <= s.max_unseen;
      if (shape == Shape::NotUpright || !continues) {
        length = 0;
        upright = boxed = false;
      }
      if (shape == Shape::NotUpright) continue;
      length += own[i];
      upright = upright || shape == Shape::Upright;
      boxed = boxed || m[i].w > 0;
      if (upright || !boxed) best = std::max(best, length);
    }
    return best >= r.near_collision_duration ? DefinitionFailure::Holds : DefinitionFailure::NotUpright;
  }
  // tailgating
  const double run = longestRun(m, ia, ib, s.max_unseen, [&](std::size_t i) {
    const double v = m[i].ego_speed;
    return leadInLane(i) && v > r.tailgate_min_speed && gap(i) < r.tailgate_headway * v;
  }, frame);
  return run >= r.tailgate_duration ? DefinitionFailure::Holds : DefinitionFailure::HeadwayTooLong;
}

}  // namespace

DefinitionFailure checkDefinition(Detection& d, const WorldHistory& world, const DefinitionSettings& s) {
  if (world.empty() || d.end < world.firstTime() || d.start > world.lastTime())
    return DefinitionFailure::OutsideTheStream;
  d.start = std::max(d.start, world.firstTime());
  d.end = std::min(d.end, world.lastTime());
  if (!(d.end > d.start)) return DefinitionFailure::ZeroLength;
  if (isSuddenStop(d.event) || d.event == event_type::kLongStopping || d.event == event_type::kSuddenAcceleration)
    return checkEgo(d, world, s);
  if (d.event == event_type::kOvertake || d.event == event_type::kOvertaken || d.event == event_type::kCutIn ||
      d.event == event_type::kNearCollision || d.event == event_type::kTailgating)
    return checkActor(d, world, s);
  return DefinitionFailure::Holds;
}

}  // namespace ppd::ev
