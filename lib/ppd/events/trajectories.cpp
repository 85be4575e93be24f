#include "ppd/events/trajectories.hpp"
#include "ppd/file.hpp"

#include "ppd/json.hpp"

#include <fstream>
#include <iterator>
#include <limits>
#include <map>

namespace ppd::ev {

namespace {

double num(const Json& o, const char* key, double fallback = 0) {
  const Json* v = o.find(key);
  return v && v->isNumber() ? v->asNumber() : fallback;
}

ObjectClass classOf(const Json& o, const char* key = "class") {
  const Json* c = o.find(key);
  ObjectClass k = ObjectClass::None;
  if (c && c->isString()) objectClassFromName(c->asString(), k);
  return k;
}

// Every non-blank line of a JSON-lines file, parsed.
template <typename Visit>
void forEachRecord(const std::string& path, Visit visit) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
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
    visit(r);
  }
}

}  // namespace

std::vector<FrameObs> readTrajectories(const std::string& path) {
  std::vector<FrameObs> out;
  forEachRecord(path, [&](const Json& r) {
    const Json* ego = r.find("ego_motion");
    const Json* pts = r.find("pts");
    if (!ego || !ego->isObject()) return;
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
        // null: no road position (NaN in the meta, docs/metadata.md), as
        // ppdevents sees it.
        const double unknown = std::numeric_limits<double>::quiet_NaN();
        o.x = num(t, "ego_x", unknown);
        o.z = num(t, "ego_z", unknown);
        o.vx = num(t, "ego_vx", unknown);
        o.vz = num(t, "ego_vz", unknown);
        o.world_x = num(t, "world_x", unknown);
        o.world_z = num(t, "world_z", unknown);
        o.predicted = state && state->isString() && state->asString() == "lost";
        // Recordings stripped to what the recogniser read before (models/chain)
        // have neither: every frame matched, no box.
        o.matched = num(t, "missed", 0) == 0;
        o.box_w = num(t, "w", 0);
        o.box_h = num(t, "h", 0);
        f.tracks.push_back(o);
      }
    out.push_back(std::move(f));
  });
  return out;
}

std::vector<Detection> readRecordedEvents(const std::string& path) {
  std::vector<Detection> out;
  std::map<uint64_t, std::size_t> slot;  // event id -> index in out
  forEachRecord(path, [&](const Json& r) {
    const Json* events = r.find("events");
    if (!events || !events->isArray()) return;
    for (const Json& e : events->asArray()) {
      const Json* type = e.find("type");
      if (!type || !type->isString()) continue;
      Detection d;
      d.event = type->asString();
      d.start = num(e, "start_stream_time") * 1e-9;
      d.end = num(e, "end_stream_time") * 1e-9;
      d.confidence = num(e, "confidence");
      d.cause = classOf(e, "cause");
      d.mean_speed = num(e, "mean_speed");
      d.distance = num(e, "distance");
      d.start_x = num(e, "start_x");
      d.start_z = num(e, "start_z");
      d.end_x = num(e, "end_x");
      d.end_z = num(e, "end_z");
      if (const Json* actors = e.find("actors"); actors && actors->isArray())
        for (const Json& a : actors->asArray())
          if (a.isNumber()) d.actors.push_back(uint64_t(a.asNumber()));
      const uint64_t id = uint64_t(num(e, "id"));
      const auto [it, fresh] = slot.emplace(id, out.size());
      if (fresh) out.push_back(std::move(d));
      else out[it->second] = std::move(d);
    }
  });
  return out;
}

std::vector<LabelledInterval> readGroundTruthEvents(const std::string& path) {
  const std::optional<std::string> read = readFile(path);
  if (!read) throw std::runtime_error("cannot read " + path);
  const std::string& text = *read;
  Json j;
  try {
    j = Json::parse(text);
  } catch (const JsonError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  const Json* events = j.find("events");
  if (!events || !events->isArray()) throw std::runtime_error(path + ": no \"events\" list");
  std::vector<LabelledInterval> out;
  for (const Json& e : events->asArray()) {
    const Json* type = e.find("type");
    if (!type || !type->isString()) continue;
    out.push_back({type->asString(), num(e, "start"), num(e, "end")});
  }
  return out;
}

}  // namespace ppd::ev
