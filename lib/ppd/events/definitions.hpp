// Checks at report time: a recognised event is reported only when the ego
// motion and its actor's track satisfy the event's written definition
// (docs/events.md, the thresholds of ppd::EventRules). The trees learn events
// from sub-events and can be fooled by what no training drive showed (a
// parked car passed on a real street, steady freeway driving with a noisy
// acceleration); the definition is the last word on what an event is.
#pragma once

#include "ppd/events/observation.hpp"
#include "ppd/event_rules.hpp"

#include <cstdint>
#include <deque>
#include <map>
#include <string>

namespace ppd::ev {

struct Detection;  // recogniser.hpp, which includes this

// What the checks need of the frames seen: the ego's speed and acceleration,
// and every track's ego-relative position and velocity, over the look-back.
class WorldHistory {
 public:
  struct EgoSample {
    double t, speed, accel;
  };
  struct ActorSample {
    double t, x, z, vx, vz;  // TrackObs's
    double ego_speed;        // the ego's at that frame: world = relative + ego
    double ego_yaw_rate;     // rad/s, positive turning right
    bool predicted;          // TrackObs's: the tracker's guess, not a measurement
    bool matched;            // TrackObs's: a detection was matched in this frame
    double w, h;             // TrackObs's box, pixels (0: not known)
  };

  void push(const FrameObs& f);
  // Drops samples older than `before` (the stream's first time is kept).
  void forget(double before);
  bool empty() const { return !seen_; }
  double firstTime() const { return first_t_; }  // the stream's first frame
  double lastTime() const { return last_t_; }    // the latest frame
  const std::deque<EgoSample>& ego() const { return ego_; }
  // The samples of track `id` (frames it had a road position), or nullptr.
  const std::deque<ActorSample>* actor(uint64_t id) const;
  // The first frame track `id` had a road position in (kept while any of its
  // samples are), or nullptr.
  const ActorSample* firstSeen(uint64_t id) const;

 private:
  bool seen_ = false;
  double first_t_ = 0, last_t_ = 0;
  std::deque<EgoSample> ego_;
  std::map<uint64_t, std::deque<ActorSample>> actors_;
  std::map<uint64_t, ActorSample> first_;
};

struct DefinitionSettings {
  EventRules rules;  // the thresholds of docs/events.md
  // m: "same lane" is |Δd| < half of it. The simulator's lanes are 3.3–3.6 m,
  // highway lanes 3.5–3.75 m; the ego-relative X of a track is all we have.
  double lane_width = 3.5;
  // s either side of the reported interval where the ego and the actor are
  // looked at: the interval's ends are the anchor's shifted by learned mean
  // offsets, so they miss the true ones by a fraction of a second.
  double margin = 0.5;
  // s: accelerations, gaps and closing speeds are means over this window
  // before a threshold is applied. One frame's odometry or tracker noise
  // (σ 0.3 m/s² in the noise model, more on real video) must not make or
  // break a 0.2 s run or a peak.
  double smoothing = 0.3;
  // 1/m: on a turn "in the ego's lane" is within half a lane of both the
  // straight line ahead and the arc of the ego's yaw rate over its speed
  // (the path lies between them). A tighter arc than this (a radius below
  // 5 m) is odometry noise at a standstill.
  double max_path_curvature = 0.2;
  // s an actor may go unobserved inside a run (the detector misses a car
  // for a frame or two); as long as the sub-event detector's gap.
  double max_unseen = 0.5;
  // Same direction as the ego: the actor's forward speed over the ground
  // (median over the interval) above both of these. A parked car reads the
  // relative speed's error times the ego speed: 3 % range scale in the
  // noise model, but on KITTI 00 (ppdtrack of 2026-12) parked cars beside
  // the road read 2.9–3.6 m/s with the ego at 8–10 m/s, 30–40 % short (the
  // box's bottom point slides along the car's side as the ego nears it).
  // 5 m/s (18 km/h) is clear of that in town; 30 % of the ego's speed stays
  // below the slowest car the library overtakes (41 %: 7 against 17 m/s).
  // At freeway speed a parked car with that error would still pass: the
  // tracker's footprint has to be right for that.
  double same_direction_speed = 5.0;        // m/s
  double same_direction_fraction = 0.3;     // of the ego's median speed
  // m/s: a time to collision or a headway is measured on the lead vehicle
  // or a pedestrian, which do not come at us faster than this over the
  // ground; a bigger closing speed is a range that jumped (KITTI 00: a
  // 20-pixel car 50-70 m ahead "closing" at 50 m/s, the ego doing 6 m/s).
  double max_oncoming_speed = 3.0;
  // Lane widths: an overtake's or an overtaken car passes in a lane beside
  // the ego's, the next one or the one beyond it (a freeway's second lane
  // over: solidWhiteRight's grey sedan, 6.7 m to the left), so its median
  // lateral offset over the interval is at most this. KITTI 00 reported an
  // overtake of a track coasting 18-25 m to the left (no lane at all).
  double max_pass_lanes = 2.5;
  // m: an overtaken car is seen within 15 m ahead (the table's end of the
  // pass), or it comes into view during the pass no farther than this. A car
  // in a lane beside ours enters a dashcam's view only where the view's edge
  // reaches its lane: a 58-65° wide view (solidWhiteRight's f ≈ 870 px on
  // 960: 58°) meets a car up to max_pass_lanes over (8.75 m) 14-16 m ahead,
  // and the tracker reports it 3 frames later; monocular range on a box the
  // frame's side cuts errs by a quarter (real-footage.json's labels: ±30 %;
  // solidWhiteRight's grey sedan is first placed 15.5 m ahead where the
  // labels put it near 10 m). 16 m × 1.25 = 20 m. A car far ahead pulling
  // away under a new track id (the false overtakens of the chain drives,
  // 35-93 m) was in view long before; it is not entering.
  double pass_far_entering = 20.0;
  // An actor of a near collision is an upright object: its box, in the
  // frames a detection was matched to it, grows with 1/range as it nears, in
  // width and in height. A painted marking or a shadow lies flat on the road:
  // its image height grows with 1/range² (foreshortening), and a fixed-aspect
  // detector window (HOG) on it grows with whichever side it fits; a track
  // hopping between road patches (KITTI 00's shadow edges) does not grow at
  // all. Over up to `upright_lookback` s before a frame, once the range has
  // shrunk by at least `upright_min_range` (ln: 26 %; below that, HOG's
  // 15 % scale steps hide the difference), the growth of ln(width) over that
  // of ln(1/range) must lie within [min, max]: halfway from an upright
  // object's 1 to a box that does not grow (0) and to a flat one's 2; the
  // height may outgrow the width by at most half the range's change (flat:
  // by all of it). A box the frame's bottom cuts grows less in height, which
  // passes. The 0.2 s run needs no frame that contradicts this and one that
  // confirms it (a track's first frames cannot tell); tracks without boxes
  // are not judged.
  double upright_lookback = 1.5;      // s
  double upright_min_range = 0.3;     // ln(range before / range now)
  double upright_growth_min = 0.5;
  double upright_growth_max = 1.5;
};

// Why an event was not reported, or Holds.
enum class DefinitionFailure {
  Holds,
  OutsideTheStream,     // nothing of it lies between the first and the last frame
  ZeroLength,           // empty once clamped to the frames seen
  NoEgoMotion,          // no ego samples in its interval
  BrakingTooSoft,       // sudden stop: peak deceleration below 0.4 g
  NoStandstill,         // sudden stop: not below 0.5 m/s within 3 s of the peak
  NotStoppedLongEnough, // long stopping: not below 0.3 m/s for 15 s
  AccelerationTooShort, // sudden acceleration: not ≥ 0.3 g for 1 s
  NoActor,              // an event about a track without one (or never seen)
  NotSameDirection,     // overtake, overtaken, cut-in: a parked or oncoming car
  NotBeside,            // overtake, overtaken: the actor is not in a lane beside the ego's
  NotPassing,           // overtake: the ego does not gain on it; overtaken: it does not gain on the ego
  NeverNear,            // overtake: never within 5 m ahead; overtaken: never within 15 m (a car far ahead pulling away)
  NoSidewaysMotion,     // cut-in: not moving into the lane at > 0.2 m/s
  NotEndingInLane,      // cut-in: not in the ego's lane 0–30 m ahead at its end
  NotStartingOutside,   // cut-in: never outside the ego's lane
  TimeToCollisionTooLong,  // near collision: not below 2.0 s for 0.2 s
  NotUpright,           // near collision: below 2.0 s only while the actor's box did not grow as an upright object's
  HeadwayTooLong,       // tailgating: not below 1.0 s for 3 s above 5 m/s
};
const char* definitionFailureName(DefinitionFailure f);

// Clamps `d`'s interval to the frames `world` has seen (an event neither
// starts before the stream's first frame nor ends after its latest), then
// checks it against its event's definition. Events this does not know (taught
// by a user) get the interval checks only.
DefinitionFailure checkDefinition(Detection& d, const WorldHistory& world,
                                  const DefinitionSettings& s = DefinitionSettings());

}  // namespace ppd::ev
