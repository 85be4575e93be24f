// The diary's exports: events as JSON and CSV, trajectories as GeoJSON.
#include "ppd/diary/diary.hpp"
#include "ppd/diary/event_json.hpp"  // eventToJson: the rows of each export
#include "ppd/json.hpp"

#include <cstdio>
#include <ctime>
#include <string>

namespace ppd::diary {

std::string isoUtc(int64_t wall_ns) {
  if (wall_ns == kNoTime) return "";
  // Floor division, so that times before 1970 still print the right second.
  int64_t secs = wall_ns / 1000000000;
  int64_t rem = wall_ns % 1000000000;
  if (rem < 0) {
    rem += 1000000000;
    secs--;
  }
  const std::time_t t = std::time_t(secs);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(buf + n, sizeof buf - n, ".%03dZ", int(rem / 1000000));
  return buf;
}

namespace {

// RFC 4180: quoted when it holds a separator, a quote or a line break; inner
// quotes doubled. Nothing else is changed, so a name reads back verbatim.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string number(double v) { return Json(v).dump(); }
std::string timeField(int64_t ns) { return ns == kNoTime ? "" : number(double(ns) / 1e9); }

}  // namespace

std::string eventsToJson(const std::vector<Event>& events) {
  Json all = Json::array();
  for (const Event& e : events) all.push(eventToJson(e));
  return all.dump() + "\n";
}

std::string eventsToCsv(const std::vector<Event>& events) {
  std::string out =
      "drive,id,type,complete,wall_start,wall_end,start,end,stream_start,stream_end,confidence,cause,mean_speed,"
      "distance,start_x,start_z,end_x,end_z,stop_distance,peak_deceleration,actors,clips\r\n";
  for (const Event& e : events) {
    std::string actors, clips;
    for (uint64_t a : e.actors) actors += (actors.empty() ? "" : " ") + std::to_string(a);
    for (const Clip& c : e.clips) clips += (clips.empty() ? "" : " ") + c.path;
    const std::string fields[] = {std::to_string(e.drive_id), std::to_string(e.event_id), csvField(e.type),
                                  e.complete ? "1" : "0", isoUtc(e.start_wall_ns), isoUtc(e.end_wall_ns),
                                  timeField(e.start_running_ns), timeField(e.end_running_ns),
                                  timeField(e.start_stream_ns), timeField(e.end_stream_ns), number(e.confidence),
                                  csvField(e.cause), number(e.mean_speed), number(e.distance), number(e.start_x),
                                  number(e.start_z), number(e.end_x), number(e.end_z), number(e.stop_distance),
                                  number(e.peak_deceleration), actors, csvField(clips)};
    bool first = true;
    for (const std::string& f : fields) {
      if (!first) out += ',';
      out += f;
      first = false;
    }
    out += "\r\n";
  }
  return out;
}

std::string trajectoryToGeoJson(const std::vector<DriveTrajectory>& drives, const std::vector<Event>& events) {
  Json features = Json::array();
  for (const DriveTrajectory& d : drives) {
    Json coords = Json::array();
    Json times = Json::array(), speeds = Json::array();
    for (const TrajectorySample& s : d.samples) {
      coords.push(Json(Json::Array{Json(s.x), Json(s.z)}));
      times.push(s.t);
      speeds.push(s.speed);
    }
    Json f = Json::object();
    f["type"] = "Feature";
    f["geometry"] = Json::object();
    f["geometry"]["type"] = "LineString";
    f["geometry"]["coordinates"] = std::move(coords);
    f["properties"] = Json::object();
    f["properties"]["kind"] = "trajectory";
    f["properties"]["drive"] = d.drive.id;
    f["properties"]["source"] = d.drive.info.source_uri;
    f["properties"]["wall_start"] = wallTimeJson(d.drive.info.start_wall_ns);
    f["properties"]["distance"] = d.drive.totals.distance;
    f["properties"]["duration"] = d.drive.totals.duration;
    f["properties"]["t"] = std::move(times);
    f["properties"]["speed"] = std::move(speeds);
    features.push(std::move(f));
  }
  for (const Event& e : events) {
    Json f = Json::object();
    f["type"] = "Feature";
    f["geometry"] = Json::object();
    f["geometry"]["type"] = "Point";
    f["geometry"]["coordinates"] = Json(Json::Array{Json(e.start_x), Json(e.start_z)});
    f["properties"] = eventToJson(e);
    f["properties"]["kind"] = "event";
    features.push(std::move(f));
  }
  Json all = Json::object();
  all["type"] = "FeatureCollection";
  // Not WGS 84: metres in each drive's own frame (x right, z forward at its
  // first frame). Said in foreign members, as RFC 7946 section 6.1 allows.
  all["units"] = "m";
  all["frame"] = "drive: x right and z forward of the camera at the drive's first frame";
  all["features"] = std::move(features);
  return all.dump() + "\n";
}

}  // namespace ppd::diary
