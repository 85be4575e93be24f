#include "ppd/events/trajectories.hpp"

#include "ppd/json.hpp"

#include <fstream>

namespace ppd::ev {

namespace {

double num(const Json& o, const char* key, double fallback = 0) {
  const Json* v = o.find(key);
  return v && v->isNumber() ? v->asNumber() : fallback;
}

ObjectClass classOf(const Json& o) {
  const Json* c = o.find("class");
  if (!c || !c->isString()) return ObjectClass::None;
  for (ObjectClass k : {ObjectClass::Pedestrian, ObjectClass::Vehicle, ObjectClass::Cyclist})
    if (c->asString() == objectClassName(k)) return k;
  return ObjectClass::None;
}

}  // namespace

std::vector<FrameObs> readTrajectories(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<FrameObs> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    n++;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    Json r;
    try {
      r = Json::parse(line);
    } catch (const JsonError& e) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": " + e.what());
    }
    const Json* ego = r.find("ego_motion");
    const Json* pts = r.find("pts");
    if (!ego || !ego->isObject()) continue;
    FrameObs f;
    f.index = int64_t(out.size());
    f.t = pts && pts->isNumber() ? pts->asNumber() * 1e-9 : out.size() / 30.0;
    const Json* valid = ego->find("valid");
    f.ego_valid = !valid || !valid->isBool() || valid->asBool();
    f.x = num(*ego, "x");
    f.z = num(*ego, "z");
    f.yaw = num(*ego, "yaw");
    f.speed = num(*ego, "speed");
    f.accel = num(*ego, "accel_long");
    f.yaw_rate = num(*ego, "yaw_rate");
    if (const Json* tracks = r.find("tracks"); tracks && tracks->isArray())
      for (const Json& t : tracks->asArray()) {
        const Json* state = t.find("state");
        if (state && state->isString() && state->asString() == "tentative") continue;
        TrackObs o;
        o.id = uint64_t(num(t, "id"));
        o.cls = classOf(t);
        o.x = num(t, "ego_x");
        o.z = num(t, "ego_z");
        o.vx = num(t, "ego_vx");
        o.vz = num(t, "ego_vz");
        o.world_x = num(t, "world_x");
        o.world_z = num(t, "world_z");
        f.tracks.push_back(o);
      }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace ppd::ev
