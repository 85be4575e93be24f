#include "api.hpp"

#include "ppd/diary/event_json.hpp"
#include "ppd/json.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <vector>

namespace ppd::serve {

using namespace ppd::diary;

namespace {

double number(const QueryParams& q, const std::string& name) {
  const std::string& v = q.at(name);
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || !std::isfinite(d)) throw ApiError(400, name + " takes a number, not \"" + v + "\"");
  return d;
}

std::optional<double> optionalNumber(const QueryParams& q, const std::string& name) {
  const auto it = q.find(name);
  if (it == q.end() || it->second.empty()) return std::nullopt;  // an empty form field is no filter
  return number(q, name);
}

// A drive id: a whole number an int64_t holds (converting a double outside
// that range is undefined behaviour, not just a wrong id).
std::optional<int64_t> optionalDriveId(const QueryParams& q) {
  const std::optional<double> v = optionalNumber(q, "drive");
  if (!v) return std::nullopt;
  if (!(*v >= -9.2e18 && *v <= 9.2e18) || std::trunc(*v) != *v)
    throw ApiError(400, "drive takes a drive id, not \"" + q.at("drive") + "\"");
  return int64_t(*v);
}

// Unix seconds as nanoseconds: what an int64_t holds (years 1678 to 2262).
std::optional<int64_t> optionalWallNs(const QueryParams& q, const std::string& name) {
  const std::optional<double> v = optionalNumber(q, name);
  if (!v) return std::nullopt;
  if (!(std::abs(*v) <= 9.2e9)) throw ApiError(400, name + " is not a date a diary can hold: \"" + q.at(name) + "\"");
  return int64_t(std::llround(*v * 1e9));
}

int64_t wholeNumber(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end) throw ApiError(404, "no " + what + " \"" + text + "\"");
  return v;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::vector<std::string> segments(const std::string& path) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t slash = path.find('/', begin);
    const std::string part = path.substr(begin, slash == std::string::npos ? std::string::npos : slash - begin);
    if (!part.empty()) out.push_back(part);
    if (slash == std::string::npos) break;
    begin = slash + 1;
  }
  return out;
}

Json driveJson(const Drive& d) {
  Json j = Json::object();
  j["id"] = d.id;
  j["source"] = d.info.source_uri;
  j["wall_start"] = d.info.start_wall_ns == kNoTime ? Json() : Json(isoUtc(d.info.start_wall_ns));
  j["wall_clock"] = d.info.wall_clock;
  // A fleet's diary names the car and who drove (schema version 4).
  j["vehicle"] = d.info.vehicle ? Json(*d.info.vehicle) : Json();
  j["driver"] = d.info.driver ? Json(*d.info.driver) : Json();
  j["duration"] = d.totals.duration;
  j["distance"] = d.totals.distance;
  j["stopped"] = d.totals.stopped;
  return j;
}

Json summaryJson(const Summary& s) {
  Json j = Json::object();
  j["drives"] = s.drives;
  j["duration"] = s.duration;
  j["distance"] = s.distance;
  j["driving"] = s.driving();
  j["stopped"] = s.stopped;
  j["events"] = s.events;
  j["per_hour"] = s.perHour();
  j["per_100km"] = s.per100km();
  Json by_type = Json::object();
  for (const auto& [type, n] : s.by_type) by_type[type] = n;
  j["by_type"] = std::move(by_type);
  return j;
}

// A member of the mark's body that must be a whole number.
int64_t bodyInteger(const Json& body, const char* name) {
  const Json* v = body.find(name);
  if (!v || !v->isNumber() || std::trunc(v->asNumber()) != v->asNumber() || v->asNumber() < 0 ||
      v->asNumber() > 9.0e15)
    throw ApiError(400, std::string("the mark needs \"") + name + "\", a whole number");
  return int64_t(v->asNumber());
}

double bodySeconds(const Json& body, const char* name) {
  const Json* v = body.find(name);
  if (!v || !v->isNumber() || !std::isfinite(v->asNumber()) || v->asNumber() < 0 || v->asNumber() > 1e7)
    throw ApiError(400, std::string("a marked stretch needs \"") + name + "\", seconds into the drive");
  return v->asNumber();
}

}  // namespace

Json markJson(const Mark& m) {
  Json j = Json::object();
  j["id"] = m.id;
  j["drive"] = m.drive_id;
  j["event"] = m.event_id ? Json(*m.event_id) : Json();
  j["mark"] = m.kind;
  j["name"] = m.event;
  j["start"] = m.start_running_ns == kNoTime ? Json() : Json(m.start_running_ns / 1e9);
  j["end"] = m.end_running_ns == kNoTime ? Json() : Json(m.end_running_ns / 1e9);
  j["marked_at"] = m.marked_wall_ns == kNoTime ? Json() : Json(isoUtc(m.marked_wall_ns));
  return j;
}

EventFilter filterFrom(const QueryParams& q) {
  EventFilter f;
  if (auto it = q.find("type"); it != q.end() && !it->second.empty()) f.type = it->second;
  // Unix seconds; the page converts its local-time fields.
  f.from_wall_ns = optionalWallNs(q, "from");
  f.to_wall_ns = optionalWallNs(q, "to");
  if (auto v = optionalNumber(q, "min_speed")) f.min_speed = *v / 3.6;
  f.drive_id = optionalDriveId(q);
  if (auto it = q.find("vehicle"); it != q.end() && !it->second.empty()) f.vehicle = it->second;
  const auto near = q.find("near");
  const std::optional<double> radius = optionalNumber(q, "radius");
  if (near != q.end() && !near->second.empty()) {
    const std::size_t comma = near->second.find(',');
    if (comma == std::string::npos || !radius || *radius < 0)
      throw ApiError(400, "near takes \"x,z\" in metres with a radius");
    const QueryParams parts{{"near x", near->second.substr(0, comma)}, {"near z", near->second.substr(comma + 1)}};
    f.near = Place{number(parts, "near x"), number(parts, "near z"), *radius};
  } else if (radius) {
    throw ApiError(400, "radius goes with near=x,z");
  }
  return f;
}

bool matchesText(const Event& e, const std::string& text) {
  const std::string needle = lower(text);
  if (needle.empty()) return true;
  for (const std::string& hay : {e.type, e.cause, isoUtc(e.start_wall_ns), "#" + std::to_string(e.event_id)})
    if (lower(hay).find(needle) != std::string::npos) return true;
  return false;
}

DiaryApi::DiaryApi(const Diary& diary, const ClipFolder& clips, std::string diary_dir)
    : diary_(diary), clips_(clips), diary_dir_(std::move(diary_dir)) {}

std::string DiaryApi::get(const std::string& path, const QueryParams& query) const {
  const std::vector<std::string> parts = segments(path);
  // Each clip gets the URL the viewer plays it from, or null when the file
  // is outside the served folder.
  // The driver's marks, and how far into its drive each event starts.
  std::map<std::pair<int64_t, uint64_t>, std::string> marks;
  for (const Mark& m : diary_.marks())
    if (m.event_id) marks[{m.drive_id, *m.event_id}] = m.kind;
  auto eventWithUrls = [&](const Event& e) {
    Json j = eventToJson(e);
    const auto mark = marks.find({e.drive_id, e.event_id});
    j["mark"] = mark == marks.end() ? Json() : Json(mark->second);
    j["into_drive"] = e.start_running_ns == kNoTime ? Json()
                                                    : Json(diary_.odometerAt(e.drive_id, e.start_running_ns / 1e9));
    Json& clips = j["clips"];
    for (std::size_t i = 0; i < e.clips.size(); i++) {
      const std::optional<std::string> url = clips_.urlFor(e.clips[i].path, diary_dir_);
      clips.asArray()[i]["url"] = url ? Json(*url) : Json();
    }
    return j;
  };

  if (parts.size() == 1 && parts[0] == "events") {
    const auto text = query.find("q");
    Json out = Json::array();
    for (const Event& e : diary_.events(filterFrom(query)))
      if (text == query.end() || matchesText(e, text->second)) out.push(eventWithUrls(e));
    return out.dump();
  }
  if (parts.size() == 1 && parts[0] == "marks") {
    Json out = Json::array();
    for (const Mark& m : diary_.marks(optionalDriveId(query))) out.push(markJson(m));
    return out.dump();
  }
  if (parts.size() == 1 && parts[0] == "summary") {
    return summaryJson(diary_.summary(optionalDriveId(query))).dump();
  }
  if (parts.size() == 1 && parts[0] == "drives") {
    Json out = Json::array();
    for (const Drive& d : diary_.drives()) {
      Json j = driveJson(d);
      j["events"] = diary_.summary(d.id).events;
      out.push(std::move(j));
    }
    return out.dump();
  }
  if (parts.size() >= 2 && parts[0] == "drives") {
    const int64_t id = wholeNumber(parts[1], "drive");
    const std::optional<Drive> drive = diary_.drive(id);
    if (!drive) throw ApiError(404, "no drive " + parts[1]);
    if (parts.size() == 2) {
      Json j = driveJson(*drive);
      j["summary"] = summaryJson(diary_.summary(id));
      return j.dump();
    }
    if (parts.size() == 3 && parts[2] == "trajectory") {
      // Columns rather than one object per sample: a third of the bytes.
      Json t = Json::array(), x = Json::array(), z = Json::array(), speed = Json::array(),
           odometer = Json::array(), stopped = Json::array();
      for (const TrajectorySample& s : diary_.trajectory(id)) {
        t.push(s.t);
        x.push(s.x);
        z.push(s.z);
        speed.push(s.speed);
        odometer.push(s.odometer);
        stopped.push(s.stopped);
      }
      Json j = Json::object();
      j["drive"] = id;
      j["t"] = std::move(t);
      j["x"] = std::move(x);
      j["z"] = std::move(z);
      j["speed"] = std::move(speed);
      j["odometer"] = std::move(odometer);
      j["stopped"] = std::move(stopped);
      return j.dump();
    }
    if (parts.size() == 4 && parts[2] == "events") {
      const int64_t event_id = wholeNumber(parts[3], "event");
      EventFilter f;
      f.drive_id = id;
      for (const Event& e : diary_.events(f)) {
        if (int64_t(e.event_id) != event_id) continue;
        Json j = eventWithUrls(e);
        // The actors' paths, for the map (the paper's Figure 18).
        Json tracks = Json::array();
        for (const Track& tr : diary_.tracks(id)) {
          if (std::find(e.actors.begin(), e.actors.end(), tr.track_id) == e.actors.end()) continue;
          Json tj = Json::object();
          tj["id"] = tr.track_id;
          tj["class"] = tr.object_class;
          tj["vehicle_type"] = tr.vehicle_type;
          Json t = Json::array(), x = Json::array(), z = Json::array();
          for (const TrackSample& s : tr.samples) {
            t.push(s.t);
            x.push(s.world_x);
            z.push(s.world_z);
          }
          tj["t"] = std::move(t);
          tj["x"] = std::move(x);
          tj["z"] = std::move(z);
          tracks.push(std::move(tj));
        }
        j["tracks"] = std::move(tracks);
        return j.dump();
      }
      throw ApiError(404, "drive " + parts[1] + " has no event " + parts[3]);
    }
  }
  throw ApiError(404, "no such API path: /api" + path);
}

std::string DiaryApi::postMark(const std::string& text) const {
  Json body;
  try {
    body = Json::parse(text);
  } catch (const JsonError& e) {
    throw ApiError(400, std::string("the mark is not JSON: ") + e.what());
  }
  if (!body.isObject()) throw ApiError(400, "the mark is a JSON object");
  for (const auto& [key, value] : body.asObject())
    if (key != "drive" && key != "event" && key != "mark" && key != "id" && key != "name" && key != "start" &&
        key != "end")
      throw ApiError(400, "a mark has no \"" + key + "\"");
  const Json* kind = body.find("mark");
  if (!kind || !(kind->isNull() || kind->isString()))
    throw ApiError(400, "the mark needs \"mark\": \"reviewed\", \"false-alarm\", \"event\" or null");

  Mark m;
  if (body.find("id")) {
    // A stored mark taken away by its id (how a marked stretch goes).
    if (!kind->isNull()) throw ApiError(400, "a mark given by \"id\" can only be taken away (\"mark\": null)");
    const int64_t id = bodyInteger(body, "id");
    Diary rw(diary_.path());
    if (!rw.removeMark(id)) throw ApiError(404, "no mark " + std::to_string(id));
    Json j = Json::object();
    j["removed"] = id;
    return j.dump();
  }
  m.drive_id = bodyInteger(body, "drive");
  if (!diary_.drive(m.drive_id)) throw ApiError(404, "no drive " + std::to_string(m.drive_id));
  if (body.find("event")) {
    m.event_id = uint64_t(bodyInteger(body, "event"));
    EventFilter f;
    f.drive_id = m.drive_id;
    const std::vector<Event> events = diary_.events(f);
    if (std::none_of(events.begin(), events.end(), [&](const Event& e) { return e.event_id == *m.event_id; }))
      throw ApiError(404, "drive " + std::to_string(m.drive_id) + " has no event " + std::to_string(*m.event_id));
    if (body.find("name") || body.find("start") || body.find("end"))
      throw ApiError(400, "an event's mark has no name or interval of its own");
    if (kind->isNull()) {
      Diary rw(diary_.path());
      rw.removeMark(m.drive_id, *m.event_id);
      Json j = Json::object();
      j["drive"] = m.drive_id;
      j["event"] = *m.event_id;
      j["mark"] = Json();
      return j.dump();
    }
    m.kind = kind->asString();
    if (m.kind != "reviewed" && m.kind != "false-alarm")
      throw ApiError(400, "an event is marked \"reviewed\" or \"false-alarm\", not \"" + m.kind + "\"");
  } else {
    // A stretch the driver says is an event the recogniser missed.
    if (kind->isNull() || kind->asString() != "event")
      throw ApiError(400, "a mark without \"event\" is a stretch: \"mark\": \"event\" with name, start, end");
    const Json* name = body.find("name");
    if (!name || !name->isString() || name->asString().empty() || name->asString().size() > 200)
      throw ApiError(400, "a marked stretch needs \"name\", up to 200 characters");
    const double start = bodySeconds(body, "start"), end = bodySeconds(body, "end");
    if (!(end > start)) throw ApiError(400, "a marked stretch ends after it starts");
    m.kind = "event";
    m.event = name->asString();
    m.start_running_ns = std::llround(start * 1e9);
    m.end_running_ns = std::llround(end * 1e9);
  }
  Diary rw(diary_.path());
  const int64_t id = rw.putMark(m);
  for (const Mark& stored : rw.marks(m.drive_id))
    if (stored.id == id) return markJson(stored).dump();
  throw ApiError(500, "the mark was written but cannot be read back");
}

}  // namespace ppd::serve
