// Driving scenarios for the simulator: the road, the ego car's plan, the other
// vehicles and the pedestrians. Read from JSON (docs/scenarios.md), where every
// number may be a range [lo, hi] sampled with the scenario's seed.
#pragma once

#include "ppd/json.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::sim {

// A scenario file that cannot be used, with the JSON path of the culprit.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraSpec {
  int width = 1280, height = 720;
  int fps_num = 30, fps_den = 1;
  double hfov_deg = 60.0;
  double mount_height = 1.4;  // metres above the road
  double pitch_deg = 0.0;     // positive looks down
  double fps() const { return double(fps_num) / fps_den; }
  static CameraSpec kitti();  // 1242x375, 10 fps, 1.65 m, KITTI's field of view
};

// One piece of the road's centreline: straight when curvature is 0, else a
// circular arc; curvature = dheading/ds, positive turning right.
struct RoadSegment {
  double length = 100.0;
  double curvature = 0.0;
};

struct RoadSpec {
  int lanes = 2;           // lanes in the ego's direction, right of the centre line
  int oncoming_lanes = 1;  // lanes in the other direction, left of it
  double lane_width = 3.5;
  double sidewalk_width = 3.0;
  std::vector<RoadSegment> segments;  // the road goes on straight after the last
  bool buildings = true;
  bool trees = true;
  double building_setback = 1.0;  // gap between sidewalk and facades, m
};

// When an action may start (after the previous one ended).
struct Trigger {
  enum class Kind { Immediately, AtTime, EgoWithin, ActorWithin };
  Kind kind = Kind::Immediately;
  double value = 0;   // seconds for AtTime, metres for the others
  std::string actor;  // for ActorWithin
};

struct Action {
  enum class Kind {
    Cruise,      // hold speed for `duration`
    Accelerate,  // at `rate` up to `speed`
    Brake,       // at `rate` down to `speed` (0: stop)
    Stop,        // stand still for `duration` (braking at `rate` first if moving)
    LaneChange,  // move `lanes` lanes (negative: left) over `duration`, speed held
    Walk,        // pedestrians: `cross` the road, or walk along the sidewalk for `duration`
    Stand,       // pedestrians: stand for `duration`
  };
  Kind kind = Kind::Cruise;
  Trigger trigger;
  double duration = 0;
  double speed = 0;  // target speed (accelerate, brake) or walking speed
  double rate = 0;   // m/s²
  int lanes = 0;
  bool cross = false;         // walk: across the road (else along the sidewalk)
  double direction = 1.0;     // walk along: +1 with the traffic, -1 against
};

enum class ActorKind { Car, Bus, Truck, Pedestrian };
const char* actorKindName(ActorKind k);

struct ActorSpec {
  std::string id;
  ActorKind kind = ActorKind::Car;
  double ahead = 30.0;  // start position along the road relative to the ego, m
  int lane = 0;         // vehicles: lane index (0 = rightmost, negative = oncoming: -1 nearest)
  bool right_side = true;  // pedestrians: which sidewalk
  double kerb_offset = 1.0;  // pedestrians: distance from the kerb into the sidewalk, m
  double speed = 0.0;
  double length = 4.5, width = 1.8, height = 1.5;  // body size, m
  uint32_t colour = 0x3060a0;                       // body colour, 0xRRGGBB
  int texture = -1;  // image of the renderer's texture folder for the rear; -1: drawn at random
  double spawn_time = 0;  // seconds into the scenario; `ahead` is relative to the ego then
  std::vector<Action> plan;
};

struct EgoSpec {
  int lane = 0;
  double speed = 12.0;
  std::vector<Action> plan;
};

struct Scenario {
  std::string name;
  std::string description;
  double duration = 30.0;  // seconds
  uint64_t seed = 0;
  CameraSpec camera;
  RoadSpec road;
  EgoSpec ego;
  std::vector<ActorSpec> actors;
  // Events the scenario is written to produce (checked by the tests against
  // what the labeller computes); informative only.
  std::vector<std::string> intended_events;

  // Reads a scenario; ranges are sampled with `seed`. Throws ScenarioError.
  static Scenario fromJson(const Json& json, uint64_t seed);
  static Scenario load(const std::string& path, uint64_t seed);
};

// A scenario given by path, or by name ("overtake") from the first of `dirs`
// that has it; "" when neither exists.
std::string findScenario(const std::string& name_or_path, const std::vector<std::string>& dirs);
// The scenario files of the library: every .json of the first of `dirs` that
// exists, sorted by name.
std::vector<std::string> libraryScenarios(const std::vector<std::string>& dirs);

// Deterministic random numbers, the same on every machine (splitmix64).
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed ^ 0x9e3779b97f4a7c15ull) {}
  uint64_t next();
  double uniform(double lo, double hi);  // [lo, hi)
  int below(int n);                      // [0, n)

 private:
  uint64_t state_;
};

}  // namespace ppd::sim
