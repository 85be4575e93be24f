#include "ppd/sim/scenario.hpp"
#include "ppd/file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace ppd::sim {

uint64_t Random::next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double Random::uniform(double lo, double hi) {
  const double u = double(next() >> 11) * (1.0 / 9007199254740992.0);  // 53 bits
  return lo + (hi - lo) * u;
}

int Random::below(int n) { return n <= 0 ? 0 : int(next() % uint64_t(n)); }

CameraSpec CameraSpec::kitti() {
  CameraSpec c;
  c.width = 1242;
  c.height = 375;
  c.fps_num = 10;
  c.fps_den = 1;
  // KITTI's grey camera: fx = 718.856 at 1241 px wide.
  c.hfov_deg = 2.0 * std::atan(0.5 * 1241.0 / 718.856) * 180.0 / M_PI;
  c.mount_height = 1.65;
  c.pitch_deg = 0.0;
  return c;
}

const char* actorKindName(ActorKind k) {
  switch (k) {
    case ActorKind::Car: return "car";
    case ActorKind::Bus: return "bus";
    case ActorKind::Truck: return "truck";
    case ActorKind::Pedestrian: return "pedestrian";
  }
  return "?";
}

namespace {

// Reads a scenario tree with its JSON path at hand for error messages, and
// samples every range with one generator in document order.
class Reader {
 public:
  explicit Reader(uint64_t seed) : rng_(seed) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ScenarioError("scenario " + path + ": " + what);
  }

  const Json* member(const Json& obj, const std::string& path, const char* key) const {
    if (!obj.isObject()) fail(path, std::string("is ") + Json::typeName(obj.type()) + ", not an object");
    return obj.find(key);
  }

  // A number, or [lo, hi] sampled uniformly; checked against [min, max].
  double number(const Json& obj, const std::string& path, const char* key, double def,
                double min, double max) {
    const Json* v = member(obj, path, key);
    const std::string p = path + "." + key;
    if (!v) return def;
    double x;
    if (v->isNumber()) {
      x = v->asNumber();
    } else if (v->isArray() && v->size() == 2 && v->asArray()[0].isNumber() &&
               v->asArray()[1].isNumber()) {
      const double lo = v->asArray()[0].asNumber(), hi = v->asArray()[1].asNumber();
      if (!(lo <= hi)) fail(p, "range [lo, hi] needs lo <= hi");
      x = rng_.uniform(lo, hi);
    } else {
      fail(p, "must be a number or a range [lo, hi]");
    }
    if (!(x >= min && x <= max)) {
      std::ostringstream m;
      m << "is " << x << ", outside [" << min << ", " << max << "]";
      fail(p, m.str());
    }
    return x;
  }

  int integer(const Json& obj, const std::string& path, const char* key, int def, int min, int max) {
    const Json* v = member(obj, path, key);
    if (!v) return def;
    // A range of integers samples every value in it with equal chance.
    double x = number(obj, path, key, def, min, max + 0.999999);
    if (v->isNumber() && x != std::floor(x)) fail(path + "." + key, "must be a whole number");
    return int(std::floor(x));
  }

  std::string string(const Json& obj, const std::string& path, const char* key,
                     const std::string& def) const {
    const Json* v = member(obj, path, key);
    if (!v) return def;
    if (!v->isString()) fail(path + "." + key, "must be a string");
    return v->asString();
  }

  bool boolean(const Json& obj, const std::string& path, const char* key, bool def) const {
    const Json* v = member(obj, path, key);
    if (!v) return def;
    if (!v->isBool()) fail(path + "." + key, "must be true or false");
    return v->asBool();
  }

  // One of `choices` (first is index 0).
  int choice(const Json& obj, const std::string& path, const char* key,
             std::initializer_list<const char*> choices, int def) const {
    const Json* v = member(obj, path, key);
    if (!v) return def;
    if (v->isString()) {
      int i = 0;
      for (const char* c : choices) {
        if (v->asString() == c) return i;
        i++;
      }
    }
    std::string all;
    for (const char* c : choices) all += std::string(all.empty() ? "" : ", ") + "\"" + c + "\"";
    fail(path + "." + key, "must be one of " + all);
  }

  const Json::Array& array(const Json& obj, const std::string& path, const char* key) const {
    static const Json::Array empty;
    const Json* v = member(obj, path, key);
    if (!v) return empty;
    if (!v->isArray()) fail(path + "." + key, "must be an array");
    return v->asArray();
  }

  Random& rng() { return rng_; }

 private:
  Random rng_;
};

CameraSpec readCamera(Reader& r, const Json& j, const std::string& path) {
  CameraSpec c;
  if (r.string(j, path, "preset", "dashcam") == "kitti") c = CameraSpec::kitti();
  c.width = r.integer(j, path, "width", c.width, 16, 8192);
  c.height = r.integer(j, path, "height", c.height, 16, 8192);
  c.fps_num = r.integer(j, path, "fps", c.fps_num, 1, 240);
  c.fps_den = 1;
  c.hfov_deg = r.number(j, path, "hfov_deg", c.hfov_deg, 10, 150);
  c.mount_height = r.number(j, path, "height_m", c.mount_height, 0.3, 5);
  c.pitch_deg = r.number(j, path, "pitch_deg", c.pitch_deg, -20, 30);
  return c;
}

RoadSpec readRoad(Reader& r, const Json& j, const std::string& path) {
  RoadSpec road;
  road.lanes = r.integer(j, path, "lanes", road.lanes, 1, 6);
  road.oncoming_lanes = r.integer(j, path, "oncoming_lanes", road.oncoming_lanes, 0, 6);
  road.lane_width = r.number(j, path, "lane_width", road.lane_width, 2.5, 5);
  road.sidewalk_width = r.number(j, path, "sidewalk_width", road.sidewalk_width, 0, 10);
  road.buildings = r.boolean(j, path, "buildings", road.buildings);
  road.trees = r.boolean(j, path, "trees", road.trees);
  road.building_setback = r.number(j, path, "building_setback", road.building_setback, 0, 50);
  int i = 0;
  for (const Json& s : r.array(j, path, "segments")) {
    const std::string p = path + ".segments[" + std::to_string(i++) + "]";
    RoadSegment seg;
    if (!s.isObject() || s.size() != 1) r.fail(p, "must be {\"straight\": length} or {\"arc\": {...}}");
    if (s.find("straight")) {
      seg.length = r.number(s, p, "straight", 100, 0.1, 1e6);
    } else if (const Json* a = s.find("arc")) {
      const std::string pa = p + ".arc";
      const double radius = r.number(*a, pa, "radius", 50, 5, 1e5);
      const double angle = r.number(*a, pa, "angle_deg", 90, 0.1, 360) * M_PI / 180.0;
      const int turn = r.choice(*a, pa, "turn", {"left", "right"}, 0);
      seg.length = radius * angle;
      seg.curvature = (turn == 1 ? 1.0 : -1.0) / radius;
    } else {
      r.fail(p, "must be {\"straight\": length} or {\"arc\": {...}}");
    }
    road.segments.push_back(seg);
  }
  return road;
}

Trigger readTrigger(Reader& r, const Json& j, const std::string& path) {
  Trigger t;
  int n = 0;
  if (j.find("at")) {
    t.kind = Trigger::Kind::AtTime;
    t.value = r.number(j, path, "at", 0, 0, 1e7);
    n++;
  }
  if (j.find("when_ego_within")) {
    t.kind = Trigger::Kind::EgoWithin;
    t.value = r.number(j, path, "when_ego_within", 0, 0, 1e5);
    n++;
  }
  if (const Json* w = j.find("when_actor_within")) {
    const std::string p = path + ".when_actor_within";
    t.kind = Trigger::Kind::ActorWithin;
    t.actor = r.string(*w, p, "actor", "");
    if (t.actor.empty()) r.fail(p, "needs an \"actor\" id");
    t.value = r.number(*w, p, "distance", 10, 0, 1e5);
    n++;
  }
  if (n > 1) r.fail(path, "can have only one of \"at\", \"when_ego_within\", \"when_actor_within\"");
  return t;
}

std::vector<Action> readPlan(Reader& r, const Json& owner, const std::string& path, bool pedestrian) {
  std::vector<Action> plan;
  int i = 0;
  for (const Json& step : r.array(owner, path, "plan")) {
    const std::string p = path + ".plan[" + std::to_string(i++) + "]";
    if (!step.isObject() || step.size() != 1)
      r.fail(p, "must be an object with one action, for example {\"cruise\": {\"duration\": 5}}");
    const std::string& name = step.asObject()[0].first;
    const Json& a = step.asObject()[0].second;
    const std::string pa = p + "." + name;
    if (!a.isObject()) r.fail(pa, "must be an object of parameters");
    Action act;
    act.trigger = readTrigger(r, a, pa);
    if (!pedestrian && name == "cruise") {
      act.kind = Action::Kind::Cruise;
      act.duration = r.number(a, pa, "duration", 1, 0, 1e7);
    } else if (!pedestrian && name == "accelerate") {
      act.kind = Action::Kind::Accelerate;
      act.speed = r.number(a, pa, "to", 10, 0, 80);
      act.rate = r.number(a, pa, "rate", 1.5, 0.05, 15);
    } else if (!pedestrian && name == "brake") {
      act.kind = Action::Kind::Brake;
      act.speed = r.number(a, pa, "to", 0, 0, 80);
      act.rate = r.number(a, pa, "rate", 3, 0.05, 15);
    } else if (!pedestrian && name == "stop") {
      act.kind = Action::Kind::Stop;
      act.duration = r.number(a, pa, "duration", 5, 0, 1e7);
      act.rate = r.number(a, pa, "rate", 2.5, 0.05, 15);
    } else if (!pedestrian && name == "lane_change") {
      act.kind = Action::Kind::LaneChange;
      const int dir = r.choice(a, pa, "direction", {"left", "right"}, 0);
      act.lanes = r.integer(a, pa, "lanes", 1, 1, 5) * (dir == 0 ? -1 : 1);
      act.duration = r.number(a, pa, "duration", 3, 0.5, 30);
    } else if (pedestrian && name == "walk") {
      act.kind = Action::Kind::Walk;
      act.cross = r.choice(a, pa, "direction", {"along", "against", "cross"}, 0) == 2;
      act.direction = r.choice(a, pa, "direction", {"along", "against", "cross"}, 0) == 1 ? -1 : 1;
      act.speed = r.number(a, pa, "speed", 1.4, 0.1, 4);
      act.duration = r.number(a, pa, "duration", act.cross ? 0 : 10, 0, 1e7);
    } else if (pedestrian && name == "stand") {
      act.kind = Action::Kind::Stand;
      act.duration = r.number(a, pa, "duration", 3, 0, 1e7);
    } else {
      r.fail(pa, pedestrian ? "is not a pedestrian action (walk, stand)"
                            : "is not a vehicle action (cruise, accelerate, brake, stop, lane_change)");
    }
    plan.push_back(act);
  }
  return plan;
}

ActorSpec readActor(Reader& r, const Json& j, const std::string& path, int index) {
  ActorSpec a;
  a.id = r.string(j, path, "id", "actor" + std::to_string(index));
  a.kind = ActorKind(r.choice(j, path, "kind", {"car", "bus", "truck", "pedestrian"}, 0));
  a.ahead = r.number(j, path, "ahead", 30, -1e4, 1e4);
  a.speed = r.number(j, path, "speed", a.kind == ActorKind::Pedestrian ? 0 : 10, 0, 80);
  a.spawn_time = r.number(j, path, "spawn_time", 0, 0, 1e7);
  const bool ped = a.kind == ActorKind::Pedestrian;
  if (ped) {
    a.right_side = r.choice(j, path, "side", {"right", "left"}, 0) == 0;
    a.kerb_offset = r.number(j, path, "kerb_offset", 1.0, 0, 10);
    a.height = r.number(j, path, "height", 1.75, 1.0, 2.2);
    a.width = r.number(j, path, "width", 0.5, 0.3, 1.0);
    a.length = 0.3;
  } else {
    a.lane = r.integer(j, path, "lane", 0, -6, 5);
    // Sizes typical of each kind, overridable.
    const double L = a.kind == ActorKind::Bus ? 12.0 : a.kind == ActorKind::Truck ? 9.0 : 4.5;
    const double W = a.kind == ActorKind::Car ? 1.8 : 2.5;
    const double H = a.kind == ActorKind::Car ? 1.5 : a.kind == ActorKind::Bus ? 3.2 : 3.5;
    a.length = r.number(j, path, "length", L, 2, 25);
    a.width = r.number(j, path, "width", W, 1, 3);
    a.height = r.number(j, path, "height", H, 1, 5);
  }
  if (const Json* c = j.find("colour")) {
    if (!c->isString() || c->asString().size() != 7 || c->asString()[0] != '#')
      r.fail(path + ".colour", "must be \"#rrggbb\"");
    a.colour = uint32_t(std::stoul(c->asString().substr(1), nullptr, 16));
  } else {
    // A car park of plausible body colours.
    static const uint32_t palette[] = {0xe8e8e8, 0x202020, 0x808890, 0xb01818, 0x1a3a80,
                                       0xc0c0c8, 0x2a5a30, 0x705030, 0xd0b020, 0x4a4a58};
    a.colour = palette[r.rng().below(int(sizeof palette / sizeof palette[0]))];
  }
  a.texture = r.integer(j, path, "texture", -1, -1, 1 << 20);
  a.plan = readPlan(r, j, path, ped);
  return a;
}

}  // namespace

Scenario Scenario::fromJson(const Json& j, uint64_t seed) {
  Reader r(seed);
  Scenario s;
  s.seed = seed;
  if (!j.isObject()) r.fail("", "a scenario is a JSON object");
  const Json* version = j.find("version");
  if (version && (!version->isNumber() || version->asNumber() != 1))
    r.fail(".version", "only version 1 is known");
  s.name = r.string(j, "", "name", "unnamed");
  s.description = r.string(j, "", "description", "");
  s.duration = r.number(j, "", "duration", 30, 0.1, 1e7);
  if (const Json* c = j.find("camera")) s.camera = readCamera(r, *c, ".camera");
  if (const Json* rd = j.find("road")) s.road = readRoad(r, *rd, ".road");
  if (const Json* e = j.find("ego")) {
    s.ego.lane = r.integer(*e, ".ego", "lane", 0, 0, 5);
    s.ego.speed = r.number(*e, ".ego", "speed", 12, 0, 80);
    s.ego.plan = readPlan(r, *e, ".ego", false);
  }
  if (s.ego.lane >= s.road.lanes) r.fail(".ego.lane", "is beyond the road's lanes");
  int i = 0;
  for (const Json& a : r.array(j, "", "actors")) {
    const std::string p = ".actors[" + std::to_string(i) + "]";
    ActorSpec actor = readActor(r, a, p, i);
    if (actor.kind != ActorKind::Pedestrian &&
        (actor.lane >= s.road.lanes || -actor.lane > s.road.oncoming_lanes))
      r.fail(p + ".lane", "is not a lane of the road");
    for (const ActorSpec& other : s.actors)
      if (other.id == actor.id) r.fail(p + ".id", "\"" + actor.id + "\" is used twice");
    s.actors.push_back(std::move(actor));
    i++;
  }
  // Triggers must name actors that exist.
  auto check = [&](const std::vector<Action>& plan, const std::string& who) {
    for (const Action& a : plan)
      if (a.trigger.kind == Trigger::Kind::ActorWithin) {
        bool found = false;
        for (const ActorSpec& o : s.actors) found |= o.id == a.trigger.actor;
        if (!found) r.fail(who, "a trigger names the unknown actor \"" + a.trigger.actor + "\"");
      }
  };
  check(s.ego.plan, ".ego.plan");
  for (const ActorSpec& a : s.actors) check(a.plan, ".actors[" + a.id + "].plan");
  for (const Json& e : r.array(j, "", "intended_events")) {
    if (!e.isString()) r.fail(".intended_events", "must be an array of event names");
    s.intended_events.push_back(e.asString());
  }
  return s;
}

std::string findScenario(const std::string& name, const std::vector<std::string>& dirs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(name, ec)) return name;
  if (name.find('/') != std::string::npos) return "";
  for (const std::string& d : dirs) {
    const fs::path p = fs::path(d) / (name + ".json");
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return "";
}

std::vector<std::string> libraryScenarios(const std::vector<std::string>& dirs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const std::string& d : dirs) {
    if (!fs::is_directory(d, ec)) continue;
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().extension() == ".json") out.push_back(e.path().string());
    std::sort(out.begin(), out.end());
    if (!out.empty()) return out;
  }
  return {};
}

Scenario Scenario::load(const std::string& path, uint64_t seed) {
  const std::optional<std::string> text = readFile(path);
  if (!text) throw ScenarioError("cannot open scenario file \"" + path + "\"");
  try {
    Scenario s = fromJson(Json::parse(*text), seed);
    return s;
  } catch (const JsonError& e) {
    throw ScenarioError(path + ": not JSON: " + e.what());
  } catch (const ScenarioError& e) {
    throw ScenarioError(path + ": " + e.what());
  }
}

}  // namespace ppd::sim
