// ppd-diary: reads the driving diary ppddiarysink writes (docs/diary.md).
//
//   ppd-diary list    [DIARY] [--drive N]
//   ppd-diary search  [DIARY] [--type T] [--from TIME] [--to TIME] [--min-speed KMH]
//                             [--near X,Z --radius M] [--drive N] [--vehicle NAME]
//   ppd-diary summary [DIARY] [--drive N]
//   ppd-diary export  [DIARY] --format json|csv|geojson [--output FILE] [search options]
//   ppd-diary teach   [DIARY] --drive N --from S --to S --event NAME --output LABELS.json
//                             [--trajectories METAS.jsonl] [--margin S] [--fps HZ]
//   ppd-diary teach   [DIARY] --from-marks --output LABELS.json [--drive N] [--margin S] [--fps HZ]
//   ppd-diary serve   [DIARY] [--port N] [--address IP] [--clips DIR]
//                             [--allow-host NAME]... [--token-file FILE]
//   ppd-diary import  SOURCE DESTINATION [--vehicle NAME] [--driver NAME]
//
// DIARY defaults to diary.db; a postgresql:// URI reads a fleet's shared
// diary (docs/fleet.md). TIME is "YYYY-MM-DD[THH:MM[:SS]]" in local
// time, with a trailing Z for UTC, or "@" and Unix seconds. The diary is
// opened read-only, so these commands are safe while a pipeline writes it.
#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"
#include "serve/server.hpp"
#include "ppd/file.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

using namespace ppd;
using namespace ppd::diary;
namespace fs = std::filesystem;

namespace {

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: ppd-diary list    [DIARY] [--drive N]\n"
               "       ppd-diary search  [DIARY] [--type T] [--from TIME] [--to TIME] [--min-speed KMH]\n"
               "                                 [--near X,Z --radius M] [--drive N] [--vehicle NAME]\n"
               "       ppd-diary summary [DIARY] [--drive N]\n"
               "       ppd-diary export  [DIARY] --format json|csv|geojson [--output FILE] [search options]\n"
               "       ppd-diary teach   [DIARY] --drive N --from S --to S --event NAME --output LABELS.json\n"
               "                                 [--trajectories METAS.jsonl] [--margin S] [--fps HZ]\n"
               "       ppd-diary teach   [DIARY] --from-marks --output LABELS.json [--drive N] [--margin S] [--fps HZ]\n"
               "                         (the viewer's marks as labels: false alarms negative, stretches positive)\n"
               "       ppd-diary serve   [DIARY] [--port N (8470)] [--address IP (127.0.0.1)] [--clips DIR]\n"
               "                                 [--allow-host NAME]... [--token-file FILE]\n"
               "                         (off loopback every request needs the token it prints)\n"
               "       ppd-diary import  SOURCE DESTINATION [--vehicle NAME] [--driver NAME]\n"
               "                         (SOURCE's drives into DESTINATION, a fleet's diary; again: no change;\n"
               "                          --vehicle, --driver for drives that do not say)\n"
               "TIME: YYYY-MM-DD[THH:MM[:SS]] local time (Z: UTC) or @UNIX-SECONDS; DIARY: diary.db by default,\n"
               "      or a shared diary's postgresql://USER@HOST/DATABASE\n");
  std::exit(2);
}

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "ppd-diary: %s\n", msg.c_str());
  std::exit(1);
}

// Every number on the command line is read whole and checked against what
// it can mean; the error names the option.
double number(const std::string& opt, const std::string& v, double min = -HUGE_VAL, double max = HUGE_VAL,
              const char* what = "a number") {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || std::isspace(static_cast<unsigned char>(v[0])) || !std::isfinite(d) || errno == ERANGE)
    fail(opt + " takes " + what + ", not \"" + v + "\"");
  if (d < min || d > max) fail(opt + " takes " + what + ", not " + v);
  return d;
}

int64_t integer(const std::string& opt, const std::string& v, int64_t min, int64_t max, const char* what) {
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end || !std::isdigit(static_cast<unsigned char>(v[0])) || errno == ERANGE || n < min || n > max)
    fail(opt + " takes " + what + ", not \"" + v + "\"");
  return n;
}

// Nanoseconds since 1970 in 64 bits reach the year 2262.
constexpr double kMaxWallSeconds = 9.2e9;

int64_t wallTime(const std::string& opt, const std::string& v) {
  if (!v.empty() && v[0] == '@')
    return int64_t(std::llround(number(opt, v.substr(1), -kMaxWallSeconds, kMaxWallSeconds,
                                       "@ and Unix seconds within the years 1678-2262") * 1e9));
  std::tm tm{};
  tm.tm_isdst = -1;
  std::string text = v;
  const bool utc = !text.empty() && (text.back() == 'Z' || text.back() == 'z');
  if (utc) text.pop_back();
  const char* rest = nullptr;
  for (const char* f : {"%Y-%m-%dT%H:%M:%S", "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M", "%Y-%m-%d %H:%M", "%Y-%m-%d"}) {
    tm = std::tm{};
    tm.tm_isdst = -1;
    rest = strptime(text.c_str(), f, &tm);
    if (rest && !*rest) break;
    rest = nullptr;
  }
  if (!rest) fail(opt + " takes YYYY-MM-DD[THH:MM[:SS]][Z] or @SECONDS, not \"" + v + "\"");
  const std::tm asked = tm;
  const std::time_t t = utc ? timegm(&tm) : std::mktime(&tm);
  // mktime carries 2026-02-30 into March: a day the calendar does not have
  // comes back changed.
  if (tm.tm_year != asked.tm_year || tm.tm_mon != asked.tm_mon || tm.tm_mday != asked.tm_mday || asked.tm_sec > 59)
    fail(opt + ": there is no such date or time as " + v);
  if (t < -kMaxWallSeconds || t > kMaxWallSeconds) fail(opt + " is out of range (years 1678-2262): " + v);
  return int64_t(t) * 1000000000;
}

std::string localTime(int64_t ns) {
  if (ns == kNoTime) return "(no time)";
  const std::time_t t = std::time_t(ns / 1000000000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[48];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S%z", &tm);
  return buf;
}

std::string duration(double s) {
  const long total = std::lround(s);
  char buf[48];
  if (total >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh %02ldm %02lds", total / 3600, total / 60 % 60, total % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm %02lds", total / 60, total % 60);
  return buf;
}

double seconds(int64_t ns) { return ns == kNoTime ? NAN : ns / 1e9; }

struct Options {
  std::string command, diary = "diary.db";
  EventFilter filter;
  std::string format, output, event, trajectories;
  std::optional<double> from_s, to_s;  // teach: drive seconds
  std::string from_text, to_text;
  double margin = 30, fps = 10;
  bool from_marks = false;
  std::optional<double> radius;
  serve::ServeOptions serve;
  std::string destination;  // import
  ImportOptions import;
};

Options parse(int argc, char** argv) {
  if (argc < 2) usage();
  Options o;
  o.command = argv[1];
  if (o.command == "--help" || o.command == "-h") usage();
  bool have_diary = false;
  std::optional<std::pair<double, double>> near;
  for (int i = 2; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--drive") o.filter.drive_id = integer(a, value(), 1, INT64_MAX, "a drive's number (1, 2, ...)");
    else if (a == "--type") o.filter.type = value();
    else if (a == "--from") o.from_text = value();
    else if (a == "--to") o.to_text = value();
    else if (a == "--min-speed") o.filter.min_speed = number(a, value(), 0, 1000, "a speed in km/h, 0 to 1000") / 3.6;
    else if (a == "--near") {
      const std::string v = value();
      const auto comma = v.find(',');
      if (comma == std::string::npos) fail("--near takes X,Z in metres");
      near = std::make_pair(number(a, v.substr(0, comma), -1e8, 1e8, "X,Z in metres"),
                            number(a, v.substr(comma + 1), -1e8, 1e8, "X,Z in metres"));
    } else if (a == "--radius") o.radius = number(a, value(), 0, 1e8, "a distance in metres, 0 or more");
    else if (a == "--format") o.format = value();
    else if (a == "--output") o.output = value();
    else if (a == "--event") o.event = value();
    else if (a == "--trajectories") o.trajectories = value();
    else if (a == "--from-marks") o.from_marks = true;
    else if (a == "--margin") o.margin = number(a, value(), 0, 3600, "seconds from 0 to 3600");
    else if (a == "--fps") o.fps = number(a, value(), 0.1, 1000, "frames a second, 0.1 to 1000");
    else if (a == "--port") o.serve.port = int(integer(a, value(), 0, 65535, "a port, 0 to 65535"));
    else if (a == "--address") o.serve.address = value();
    else if (a == "--clips") o.serve.clips = value();
    else if (a == "--allow-host") o.serve.allow_hosts.push_back(value());
    else if (a == "--token-file") o.serve.token_file = value();
    else if (a == "--vehicle") o.filter.vehicle = o.import.vehicle = value();  // import: for drives without one
    else if (a == "--driver") o.import.driver = value();
    else if (a == "--help" || a == "-h") usage();
    else if (!a.empty() && a[0] == '-') fail("unknown option " + a);
    else if (!have_diary) {
      o.diary = a;
      have_diary = true;
    } else if (o.command == "import" && o.destination.empty()) {
      o.destination = a;
    } else usage();
  }
  if (o.command == "import" && o.destination.empty()) fail("import needs a SOURCE and a DESTINATION diary");
  if (near) {
    if (!o.radius) fail("--near needs --radius M");
    o.filter.near = Place{near->first, near->second, *o.radius};
  } else if (o.radius) fail("--radius goes with --near X,Z");
  if (o.command == "teach") {
    // Drive seconds here: the interval to label, as ppd-train takes it.
    if (!o.from_text.empty()) o.from_s = number("--from", o.from_text, 0, 1e7, "seconds into the drive");
    if (!o.to_text.empty()) o.to_s = number("--to", o.to_text, 0, 1e7, "seconds into the drive");
  } else {
    if (!o.from_text.empty()) o.filter.from_wall_ns = wallTime("--from", o.from_text);
    if (!o.to_text.empty()) o.filter.to_wall_ns = wallTime("--to", o.to_text);
  }
  return o;
}

void printEvents(const Diary& d, const std::vector<Event>& events) {
  int64_t drive = -1;
  for (const Event& e : events) {
    if (e.drive_id != drive) {
      drive = e.drive_id;
      const std::optional<Drive> dr = d.drive(drive);
      std::printf("drive %lld  %s  %s", (long long)drive, dr ? localTime(dr->info.start_wall_ns).c_str() : "",
                  dr && !dr->info.source_uri.empty() ? dr->info.source_uri.c_str() : "(unknown source)");
      if (dr && dr->info.vehicle) std::printf("  vehicle %s", dr->info.vehicle->c_str());
      if (dr && dr->info.driver) std::printf("  driver %s", dr->info.driver->c_str());
      std::printf("\n");
      for (const Gap& g : d.gaps(drive))
        std::printf("  gap   %s  %7.1f-%7.1f s  no video for %.1f s  %s\n", localTime(g.start_wall_ns).c_str(),
                    seconds(g.start_running_ns), seconds(g.end_running_ns), g.seconds(), g.reason.c_str());
    }
    std::printf("  #%-4llu %s  %-24s %7.1f-%7.1f s  %5.1f km/h  %6.1f m  at (%.1f, %.1f)",
                (unsigned long long)e.event_id, localTime(e.start_wall_ns).c_str(), e.type.c_str(),
                seconds(e.start_running_ns), seconds(e.end_running_ns), e.mean_speed * 3.6, e.distance, e.start_x,
                e.start_z);
    if (!e.cause.empty() && e.cause != "none") std::printf("  cause %s", e.cause.c_str());
    if (e.stop_distance > 0) std::printf("  stop %.1f m", e.stop_distance);
    std::printf("  P=%.2f%s", e.confidence, e.complete ? "" : "  (growing)");
    for (const Clip& c : e.clips) std::printf("  clip %s", c.path.c_str());
    std::printf("\n");
  }
  if (events.empty()) std::printf("no events\n");
}

void printSummary(const char* title, const Summary& s) {
  std::printf("%s: %d drive%s, %s, %.2f km, driving %s, stopped %s\n", title, s.drives, s.drives == 1 ? "" : "s",
              duration(s.duration).c_str(), s.distance / 1000, duration(s.driving()).c_str(),
              duration(s.stopped).c_str());
  std::printf("  events %d: %.1f per hour, %.1f per 100 km\n", s.events, s.perHour(), s.per100km());
  for (const auto& [type, n] : s.by_type) std::printf("    %-24s %d\n", type.c_str(), n);
  if (s.gaps > 0) std::printf("  gaps %d: %s without video (not counted above)\n", s.gaps, duration(s.gap_time).c_str());
}

// An output file may not be the diary, its journal, or any SQLite
// database: an export or a labels file written there would destroy it.
void refuseToOverwriteADatabase(const std::string& output, const std::string& diary) {
  std::error_code ec;
  const fs::path out = fs::absolute(output, ec).lexically_normal();
  const fs::path db = fs::absolute(diary, ec).lexically_normal();
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    const fs::path part = db.string() + suffix;
    if (out == part || (fs::exists(out, ec) && fs::exists(part, ec) && fs::equivalent(out, part, ec)))
      fail("will not write over the diary" + std::string(*suffix ? "'s journal " : " ") + output +
           ": give another --output");
  }
  if (fs::is_directory(out, ec)) fail(output + " is a folder: give a file name for --output");
  std::ifstream in(out, std::ios::binary);
  char magic[16] = {};
  if (in && in.read(magic, sizeof magic) && std::string(magic, sizeof magic) == std::string("SQLite format 3\0", 16))
    fail("will not write over " + output + ": it is an SQLite database");
}

// Written beside the target and renamed over it: a failure leaves the old
// file (or none), never half of the new one.
void writeFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".ppd-tmp-" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) {
      std::error_code ec;
      fs::remove(tmp, ec);
      fail("cannot write " + path);
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail("cannot write " + path + ": " + ec.message());
  }
}

void writeOut(const Options& o, const std::string& text) {
  if (o.output.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  refuseToOverwriteADatabase(o.output, o.diary);
  writeFileAtomically(o.output, text);
}

// The stored trajectory around a marked interval, as ppdmetadump records at
// `fps` (linear between samples), with the actor tracks that were stored,
// for ppd-train's "trajectories" input.
void writeTrajectories(const std::string& path, const std::vector<TrajectorySample>& traj,
                       const std::vector<Track>& tracks, double from, double to, double fps) {
  std::ofstream out(path);
  if (!out) fail("cannot write " + path);
  std::size_t k = 0;
  double prev_speed = NAN, prev_yaw = NAN;
  const double dt = 1.0 / fps;
  for (double t = from; t <= to + 1e-9; t += dt) {
    while (k + 1 < traj.size() && traj[k + 1].t < t) k++;
    if (k + 1 >= traj.size()) break;
    const TrajectorySample& a = traj[k];
    const TrajectorySample& b = traj[k + 1];
    if (t < a.t) continue;
    const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0;
    auto mix = [u](double p, double q) { return p + (q - p) * u; };
    const double x = mix(a.x, b.x), z = mix(a.z, b.z), yaw = mix(a.yaw, b.yaw), speed = mix(a.speed, b.speed);
    const double accel = std::isnan(prev_speed) ? 0 : (speed - prev_speed) / dt;
    const double yaw_rate = std::isnan(prev_yaw) ? 0 : (yaw - prev_yaw) / dt;
    prev_speed = speed;
    prev_yaw = yaw;
    Json r = Json::object();
    r["version"] = 1;
    r["pts"] = (long long)std::llround(t * 1e9);
    Json ego = Json::object();
    ego["valid"] = true;
    ego["x"] = x;
    ego["z"] = z;
    ego["yaw"] = yaw;
    ego["speed"] = speed;
    ego["accel_long"] = accel;
    ego["yaw_rate"] = yaw_rate;
    r["ego_motion"] = std::move(ego);
    Json tj = Json::array();
    for (const Track& tr : tracks) {
      const auto& s = tr.samples;
      if (s.size() < 2 || t < s.front().t || t > s.back().t) continue;
      std::size_t j = 0;
      while (j + 2 < s.size() && s[j + 1].t < t) j++;
      const double w = s[j + 1].t > s[j].t ? (t - s[j].t) / (s[j + 1].t - s[j].t) : 0;
      const double wx = s[j].world_x + (s[j + 1].world_x - s[j].world_x) * w;
      const double wz = s[j].world_z + (s[j + 1].world_z - s[j].world_z) * w;
      const double span = s[j + 1].t - s[j].t;
      const double vx = span > 0 ? (s[j + 1].world_x - s[j].world_x) / span : 0;
      const double vz = span > 0 ? (s[j + 1].world_z - s[j].world_z) / span : 0;
      // Into the ego frame: yaw positive turns right, x right, z forward.
      const double dx = wx - x, dz = wz - z, c = std::cos(yaw), sn = std::sin(yaw);
      const double evx = vx - speed * sn, evz = vz - speed * c;
      Json o = Json::object();
      o["id"] = tr.track_id;
      o["class"] = tr.object_class;
      o["state"] = "confirmed";
      o["ego_x"] = dx * c - dz * sn;
      o["ego_z"] = dx * sn + dz * c;
      o["ego_vx"] = evx * c - evz * sn;
      o["ego_vz"] = evx * sn + evz * c;
      o["world_x"] = wx;
      o["world_z"] = wz;
      tj.push(std::move(o));
    }
    r["tracks"] = std::move(tj);
    out << r.dump() << "\n";
  }
  if (!out.flush()) fail("cannot write " + path);
}

// The labels already in `path` (none when it does not exist yet).
Json existingLabels(const std::string& path) {
  Json all = Json::array();
  const std::optional<std::string> text = ppd::readFile(path);
  if (!text) return all;
  try {
    Json old = Json::parse(*text);
    if (!old.isArray()) fail(path + " exists and is not a JSON list of labels");
    all = old;
  } catch (const JsonError&) {
    fail(path + " exists and is not a JSON list of labels");
  }
  return all;
}

int teach(const Diary& d, const Options& o) {
  if (!o.filter.drive_id || !o.from_s || !o.to_s || o.event.empty() || o.output.empty())
    fail("teach needs --drive N --from S --to S --event NAME --output LABELS.json");
  if (!(*o.to_s > *o.from_s)) fail("teach: --to must be after --from");
  const std::optional<Drive> drive = d.drive(*o.filter.drive_id);
  if (!drive) fail("no drive " + std::to_string(*o.filter.drive_id) + " in " + d.path());
  // Everything that can refuse is checked before anything is written.
  refuseToOverwriteADatabase(o.output, o.diary);
  Json all = existingLabels(o.output);
  Json label = Json::object();
  std::string traj_path = o.trajectories;
  if (traj_path.empty()) {
    // No recording of the metas: the diary's own trajectory, resampled.
    const std::vector<TrajectorySample> traj = d.trajectory(drive->id);
    if (traj.size() < 2) fail("drive " + std::to_string(drive->id) + " has no trajectory to teach from");
    const double from = std::max(traj.front().t, *o.from_s - o.margin);
    const double to = std::min(traj.back().t, *o.to_s + o.margin);
    if (*o.from_s < traj.front().t || *o.to_s > traj.back().t)
      fail("the interval is outside the drive's trajectory (" + std::to_string(traj.front().t) + " to " +
           std::to_string(traj.back().t) + " s)");
    // One trajectory file per label, named by its number, so that a second
    // label in the same file never replaces what the first one points at.
    const fs::path out = fs::path(o.output);
    for (std::size_t n = all.size() + 1;; n++) {
      traj_path = (out.parent_path() / (out.stem().string() + "." + std::to_string(n) + ".trajectories.jsonl"))
                      .string();
      if (!fs::exists(traj_path)) break;
    }
    refuseToOverwriteADatabase(traj_path, o.diary);
    writeTrajectories(traj_path, traj, d.tracks(drive->id), from, to, o.fps);
  }
  // ppd-train resolves a relative path from the labels file's folder.
  const fs::path labels_dir = fs::absolute(fs::path(o.output)).parent_path();
  const fs::path traj_abs = fs::absolute(traj_path);
  std::error_code ec;
  const fs::path rel = fs::relative(traj_abs, labels_dir, ec);
  label["trajectories"] = ec || rel.empty() ? traj_abs.string() : rel.string();
  label["event"] = o.event;
  label["start"] = *o.from_s;
  label["end"] = *o.to_s;
  // Appends to an existing labels file, so that several marks teach together.
  all.push(std::move(label));
  writeFileAtomically(o.output, all.dump() + "\n");
  std::printf("labelled %s from %.2f to %.2f s of drive %lld in %s (%zu labels); teach it with:\n"
              "  ppd-train --model my-events.json %s\n"
              "(a new my-events.json starts from the bundled model), then run ppdevents model=my-events.json\n",
              o.event.c_str(), *o.from_s, *o.to_s, (long long)drive->id, o.output.c_str(), all.size(),
              o.output.c_str());
  return 0;
}

// The viewer's marks as ppd-train's labels. Each marked event or stretch,
// with --margin around it, is a stretch of the diary's trajectory (windows
// that overlap are joined), and ppd-train takes each such stretch as one
// clip in which whatever is not labelled is a negative. So every event the
// diary has there is labelled as the recogniser reported it, except the
// false alarms, and every marked stretch is labelled with its name: a false
// alarm teaches its type a negative, a stretch its name a positive, and a
// reviewed event one more positive. A false alarm's entry names its type
// ("not-event"), so that the type is taught from that clip even when the
// clip holds no positive of it. The labels file is written anew from all
// the marks each time (they are the record), the trajectories beside it.
int teachFromMarks(const Diary& d, const Options& o) {
  if (o.output.empty()) fail("teach --from-marks needs --output LABELS.json");
  if (o.from_s || o.to_s || !o.event.empty() || !o.trajectories.empty())
    fail("teach --from-marks takes its intervals and names from the diary's marks: no --from, --to, --event "
         "or --trajectories");
  refuseToOverwriteADatabase(o.output, o.diary);
  const std::vector<Mark> marks = d.marks(o.filter.drive_id);
  if (marks.empty())
    fail("no marks in " + d.path() + (o.filter.drive_id ? " for drive " + std::to_string(*o.filter.drive_id) : "") +
         ": mark events in the viewer (ppd-diary serve) first");
  std::map<int64_t, std::vector<const Mark*>> by_drive;
  for (const Mark& m : marks) by_drive[m.drive_id].push_back(&m);

  struct Window {
    double from, to;
  };
  Json labels = Json::array();
  const fs::path out = fs::path(o.output);
  const fs::path labels_dir = fs::absolute(out).parent_path();
  std::vector<std::string> written;
  int negatives = 0, positives = 0, reviewed = 0, skipped = 0;
  for (const auto& [drive, list] : by_drive) {
    const std::vector<TrajectorySample> traj = d.trajectory(drive);
    if (traj.size() < 2) {
      std::fprintf(stderr, "ppd-diary: drive %lld has no trajectory: its %zu mark(s) teach nothing\n",
                   (long long)drive, list.size());
      skipped += int(list.size());
      continue;
    }
    std::vector<Window> windows;
    for (const Mark* m : list) {
      if (m->start_running_ns == kNoTime || m->end_running_ns == kNoTime) {
        skipped++;
        continue;
      }
      windows.push_back({std::max(traj.front().t, m->start_running_ns / 1e9 - o.margin),
                         std::min(traj.back().t, m->end_running_ns / 1e9 + o.margin)});
    }
    std::sort(windows.begin(), windows.end(), [](const Window& a, const Window& b) { return a.from < b.from; });
    std::vector<Window> joined;
    for (const Window& w : windows) {
      if (!(w.to > w.from)) continue;
      if (!joined.empty() && w.from <= joined.back().to)
        joined.back().to = std::max(joined.back().to, w.to);
      else
        joined.push_back(w);
    }
    std::map<uint64_t, std::string> kind_of;
    for (const Mark* m : list)
      if (m->event_id) kind_of[*m->event_id] = m->kind;
    EventFilter f;
    f.drive_id = drive;
    const std::vector<Event> events = d.events(f);
    const std::vector<Track> tracks = d.tracks(drive);
    for (const Window& w : joined) {
      std::string traj_path;
      for (std::size_t n = 1;; n++) {
        traj_path = (out.parent_path() / (out.stem().string() + ".marks-" + std::to_string(n) + ".trajectories.jsonl"))
                        .string();
        if (std::find(written.begin(), written.end(), traj_path) == written.end()) break;
      }
      refuseToOverwriteADatabase(traj_path, o.diary);
      writeTrajectories(traj_path, traj, tracks, w.from, w.to, o.fps);
      written.push_back(traj_path);
      std::error_code ec;
      const fs::path rel = fs::relative(fs::absolute(traj_path), labels_dir, ec);
      const std::string where = ec || rel.empty() ? fs::absolute(traj_path).string() : rel.string();
      auto entry = [&](const char* key, const std::string& name, double start, double end) {
        Json l = Json::object();
        l["trajectories"] = where;
        l[key] = name;
        l["start"] = start;
        l["end"] = end;
        labels.push(std::move(l));
      };
      for (const Event& e : events) {
        if (e.start_running_ns == kNoTime || e.end_running_ns == kNoTime) continue;
        const double s = e.start_running_ns / 1e9, t = e.end_running_ns / 1e9;
        if (t < w.from || s > w.to || !(t > s)) continue;
        const auto k = kind_of.find(e.event_id);
        if (k != kind_of.end() && k->second == "false-alarm") {
          entry("not-event", e.type, s, t);
          negatives++;
        } else {
          entry("event", e.type, s, t);
          if (k != kind_of.end()) reviewed++;
        }
      }
      for (const Mark* m : list) {
        if (m->event_id) continue;
        const double s = m->start_running_ns / 1e9, t = m->end_running_ns / 1e9;
        if (t < w.from || s > w.to) continue;
        entry("event", m->event, s, t);
        positives++;
      }
    }
  }
  if (labels.size() == 0) fail("the marks give no interval of a drive with a trajectory: nothing to teach");
  writeFileAtomically(o.output, labels.dump() + "\n");
  std::printf("%zu marks: %d false alarm%s (negatives), %d marked stretch%s (positives), %d reviewed event%s"
              "%s; %zu labels in %s, %zu trajectory file%s; teach them with:\n"
              "  ppd-train --model my-events.json %s\n",
              marks.size(), negatives, negatives == 1 ? "" : "s", positives, positives == 1 ? "" : "es", reviewed,
              reviewed == 1 ? "" : "s", skipped ? (", " + std::to_string(skipped) + " skipped").c_str() : "",
              labels.size(), o.output.c_str(), written.size(), written.size() == 1 ? "" : "s", o.output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  try {
    if (o.command == "serve") {
      o.serve.diary = o.diary;
      return serve::serveDiary(o.serve);
    }
    if (o.command != "list" && o.command != "search" && o.command != "summary" && o.command != "export" &&
        o.command != "teach" && o.command != "import")
      usage();
    if (!Diary::isServerLocation(o.diary) && !fs::exists(o.diary)) fail("no diary at " + o.diary);
    const Diary d(o.diary, Diary::Mode::ReadOnly);
    if (o.command == "import") {
      Diary into(o.destination);
      const ImportResult r = importDrives(d, into, o.import);
      std::printf("%d drives added, %d already there; %d events added\n", r.drives_added, r.drives_found,
                  r.events_added);
      return 0;
    }
    if (o.command == "list" || o.command == "search") {
      printEvents(d, d.events(o.filter));
    } else if (o.command == "summary") {
      if (o.filter.drive_id) {
        printSummary(("drive " + std::to_string(*o.filter.drive_id)).c_str(), d.summary(*o.filter.drive_id));
      } else {
        for (const Drive& dr : d.drives()) {
          std::printf("drive %lld  %s  %s\n", (long long)dr.id, localTime(dr.info.start_wall_ns).c_str(),
                      dr.info.source_uri.empty() ? "(unknown source)" : dr.info.source_uri.c_str());
          printSummary("  summary", d.summary(dr.id));
        }
        printSummary("overall", d.summary());
      }
    } else if (o.command == "export") {
      const std::vector<Event> events = d.events(o.filter);
      if (o.format == "json") {
        writeOut(o, eventsToJson(events));
      } else if (o.format == "csv") {
        writeOut(o, eventsToCsv(events));
      } else if (o.format == "geojson") {
        std::vector<DriveTrajectory> drives;
        for (const Drive& dr : d.drives())
          if (!o.filter.drive_id || dr.id == *o.filter.drive_id) drives.push_back({dr, d.trajectory(dr.id)});
        writeOut(o, trajectoryToGeoJson(drives, events));
      } else {
        fail("export needs --format json, csv or geojson");
      }
    } else {
      return o.from_marks ? teachFromMarks(d, o) : teach(d, o);
    }
  } catch (const DiaryError& e) {
    fail(e.what());
  }
  return 0;
}
