// One event as JSON (docs/diary.md): the export's rows and the viewer's.
#include "ppd/diary/event_json.hpp"

namespace ppd::diary {

namespace {

Json seconds(int64_t ns) { return ns == kNoTime ? Json() : Json(double(ns) / 1e9); }

}  // namespace

Json wallTimeJson(int64_t ns) { return ns == kNoTime ? Json() : Json(isoUtc(ns)); }

Json eventToJson(const Event& e) {
  Json j = Json::object();
  j["drive"] = e.drive_id;
  j["id"] = e.event_id;
  j["type"] = e.type;
  j["complete"] = e.complete;
  j["wall_start"] = wallTimeJson(e.start_wall_ns);
  j["wall_end"] = wallTimeJson(e.end_wall_ns);
  j["start"] = seconds(e.start_running_ns);
  j["end"] = seconds(e.end_running_ns);
  j["stream_start"] = seconds(e.start_stream_ns);
  j["stream_end"] = seconds(e.end_stream_ns);
  j["confidence"] = e.confidence;
  j["cause"] = e.cause;
  j["mean_speed"] = e.mean_speed;
  j["distance"] = e.distance;
  j["start_x"] = e.start_x;
  j["start_z"] = e.start_z;
  j["end_x"] = e.end_x;
  j["end_z"] = e.end_z;
  j["stop_distance"] = e.stop_distance;
  j["peak_deceleration"] = e.peak_deceleration;
  Json actors = Json::array();
  for (uint64_t a : e.actors) actors.push(a);
  j["actors"] = std::move(actors);
  Json clips = Json::array();
  for (const Clip& c : e.clips) {
    Json cj = Json::object();
    cj["path"] = c.path;
    cj["stream_start"] = seconds(c.start_stream_ns);
    cj["stream_end"] = seconds(c.end_stream_ns);
    clips.push(std::move(cj));
  }
  j["clips"] = std::move(clips);
  return j;
}

}  // namespace ppd::diary
