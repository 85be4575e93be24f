// The personal driving diary (paper Figures 1 and 18): drives, their
// subsampled ego trajectory, the events with their context, the tracks that
// took part in them and the event clips. Stored in one SQLite file that holds
// many drives (docs/diary.md), or in a PostgreSQL database that many
// recorders write at once (docs/fleet.md): the location's form picks the
// backend. Plain C++; no GStreamer or GLib.
//
// Durability: one transaction per event (with the trajectory samples
// buffered before it), so that a killed process or a power cut keeps
// everything up to the last commit (SQLite: WAL journal, synchronous=FULL).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::diary {

// Times are nanoseconds (as GStreamer's clock times); kNoTime when unknown.
constexpr int64_t kNoTime = -1;

// Why the diary could not be read or written. `kind` lets a caller word a
// warning (a full disk is not a corrupt file). A PostgreSQL server that
// cannot be reached or went away is Io: the write is kept in memory and the
// next one reconnects.
class DiaryError : public std::runtime_error {
 public:
  enum class Kind { ReadOnly, Full, Corrupt, CannotOpen, NewerSchema, Busy, Io, Other };
  DiaryError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

struct DriveInfo {
  std::string source_uri;               // "" when unknown
  int64_t start_wall_ns = kNoTime;      // Unix time at running time 0
  std::string wall_clock = "system";    // "reference" (GstReferenceTimestampMeta) or "system"
  std::string camera_json = "{}";       // camera settings, a JSON object
  // Which car and who drove (schema version 4); none when not given.
  std::optional<std::string> vehicle, driver;
};

// Running totals of a drive, exact (summed frame by frame by the writer, not
// from the subsampled trajectory).
struct DriveTotals {
  double duration = 0;  // s of video seen
  double distance = 0;  // m travelled
  double stopped = 0;   // s at a standstill; duration - stopped is time driving
};

struct Drive {
  int64_t id = 0;
  DriveInfo info;
  DriveTotals totals;
};

// One subsampled ego pose. Stored in centimetres, milliradians and
// milliseconds (integers take 1 to 4 bytes in SQLite, reals 8), which is
// what keeps an hour of driving well under 2 MB.
struct TrajectorySample {
  double t = 0;         // running time, s
  double x = 0, z = 0;  // drive frame, m
  double yaw = 0;       // rad
  double speed = 0;     // m/s
  double odometer = 0;  // m travelled since the drive start
  double stopped = 0;   // s stood still since the drive start
};

struct TrackSample {
  double t = 0;  // running time, s
  double world_x = 0, world_z = 0;
};

// A track that took part in an event, with where it went.
struct Track {
  uint64_t track_id = 0;
  std::string object_class;  // "pedestrian", "vehicle", "cyclist", "none"
  std::string vehicle_type;  // "car", "bus", "truck", "none"
  int64_t first_seen_ns = kNoTime, last_seen_ns = kNoTime;
  std::vector<TrackSample> samples;
};

struct Clip {
  std::string path;
  int64_t start_stream_ns = kNoTime, end_stream_ns = kNoTime;
};

struct Event {
  int64_t drive_id = 0;
  uint64_t event_id = 0;  // the stream's id; an update keeps it
  std::string type;
  bool complete = false;
  int64_t start_running_ns = kNoTime, end_running_ns = kNoTime;
  int64_t start_stream_ns = kNoTime, end_stream_ns = kNoTime;
  // Filled in by the diary from the drive's start wall clock when stored.
  int64_t start_wall_ns = kNoTime, end_wall_ns = kNoTime;
  double confidence = 0;
  std::string cause;  // "pedestrian", "vehicle", "cyclist" or "" (the ego car alone)
  double mean_speed = 0, distance = 0;
  double start_x = 0, start_z = 0, end_x = 0, end_z = 0;
  double stop_distance = 0, peak_deceleration = 0;
  std::vector<uint64_t> actors;
  // Read back only:
  int updates = 0;          // how many times the event was written
  std::vector<Clip> clips;
};

// A stretch of the drive without video: the camera stopped sending (a lost
// connection) and the source was rebuilt. Running times of the last frame
// before and the first after; wall times from the drive's start.
struct Gap {
  int64_t drive_id = 0;
  int64_t start_running_ns = kNoTime, end_running_ns = kNoTime;
  int64_t start_wall_ns = kNoTime, end_wall_ns = kNoTime;  // filled in when stored
  std::string reason;
  double seconds() const {
    return start_running_ns == kNoTime || end_running_ns == kNoTime ? 0 : (end_running_ns - start_running_ns) / 1e9;
  }
};

// A driver's judgement of the diary (the viewer's review): an event seen
// and right ("reviewed"), an event that did not happen ("false-alarm": a
// negative example for ppd-train), or a stretch of a drive the recogniser
// missed ("event", with the name the driver gives it: a positive example).
struct Mark {
  int64_t id = 0;        // the diary's; 0 before it is stored
  int64_t drive_id = 0;
  std::optional<uint64_t> event_id;  // the marked event; none for a stretch
  std::string kind;                  // "reviewed", "false-alarm", "event"
  std::string event;                 // "event": its name; else the marked event's type (read back)
  int64_t start_running_ns = kNoTime, end_running_ns = kNoTime;  // "event": the stretch; else the event's
  int64_t marked_wall_ns = kNoTime;  // when it was marked (Unix ns)
};

struct Place {
  double x = 0, z = 0, radius = 0;  // drive frame, m
};

// What `events()` returns; every field that is set must hold.
struct EventFilter {
  std::optional<std::string> type;
  std::optional<int64_t> from_wall_ns, to_wall_ns;  // events overlapping [from, to]
  std::optional<double> min_speed;                  // mean speed, m/s
  std::optional<Place> near;                        // the event's path passes within radius
  std::optional<int64_t> drive_id;
  std::optional<std::string> vehicle;               // drives of this car (DriveInfo::vehicle)
};

struct Summary {
  int drives = 0;
  double duration = 0, distance = 0, stopped = 0;  // s, m, s
  double driving() const { return duration - stopped; }
  int events = 0;
  std::map<std::string, int> by_type;
  int gaps = 0;         // stretches without video (a lost camera)
  double gap_time = 0;  // s of them; not in `duration`
  // Events per hour of video and per 100 km; 0 when there is no time or distance.
  double perHour() const { return duration > 0 ? events / (duration / 3600.0) : 0; }
  double per100km() const { return distance > 0 ? events / (distance / 100000.0) : 0; }
};

class DiaryBackend;

class Diary {
 public:
  // 1: drives, trajectory, events, tracks, clips; 2: gaps; 3: marks; 4: the
  // drives' vehicle and driver. An older SQLite diary is migrated when opened
  // for writing, and read as having no gaps (version 1), no marks (versions 1
  // and 2) or no vehicles (versions 1 to 3). A PostgreSQL diary is created
  // at the current version, with the same tables.
  static constexpr int kSchemaVersion = 4;
  // Samples held in memory while commits fail; beyond, the oldest are dropped.
  static constexpr std::size_t kMaxPendingSamples = 20000;
  // How long a write waits for another connection's write transaction (a
  // second pipeline, a reader holding BEGIN IMMEDIATE) before it fails with
  // Kind::Busy; WAL readers never block it.
  static constexpr int kBusyTimeoutMs = 5000;

  enum class Mode { ReadWrite, ReadOnly };
  // Opens (and in ReadWrite mode creates) the diary at `location`: a file's
  // path (or "file:PATH") for SQLite, a libpq URI ("postgresql://..." or
  // "postgres://...") for PostgreSQL. `max_bytes` > 0 caps an SQLite file's
  // size: writes beyond it fail as a full disk would (PostgreSQL: ignored).
  explicit Diary(const std::string& location, Mode mode = Mode::ReadWrite, int64_t max_bytes = 0);
  // Over a backend of the caller's (lib/ppd/diary/backend.hpp): a test's that
  // stalls or fails as a server would. Its location is the backend's name.
  explicit Diary(std::unique_ptr<DiaryBackend> backend, Mode mode = Mode::ReadWrite);
  ~Diary();
  Diary(const Diary&) = delete;
  Diary& operator=(const Diary&) = delete;

  // The location as given (to open the same diary again).
  const std::string& path() const { return path_; }
  // Whether `location` names a database server rather than a file.
  static bool isServerLocation(const std::string& location);

  // --- writing -----------------------------------------------------------
  int64_t beginDrive(const DriveInfo& info);
  // Buffered until the next commit() or putEvent().
  void addSample(int64_t drive_id, const TrajectorySample& s);
  void setTotals(int64_t drive_id, const DriveTotals& totals);
  // Writes the buffered samples and totals in one transaction. On failure the
  // buffer is kept (bounded) for the next try and the error thrown.
  void commit();
  // Inserts the event, or updates it if the drive already has its id, with
  // its actor tracks, in one transaction that also commits the buffer.
  void putEvent(const Event& e, const std::vector<Track>& actor_tracks = {});
  // Records a clip of an event (the event must be stored). Its own transaction.
  void addClip(int64_t drive_id, uint64_t event_id, const Clip& clip);
  // Records a gap in a drive's video, committing the buffered samples too.
  void addGap(const Gap& gap);
  // Marks an event (replacing its earlier mark) or adds a marked stretch;
  // returns the mark's id. Throws DiaryError (Other) for an event or drive
  // the diary does not have, a kind it does not know, or a stretch without
  // a name or with its end before its start.
  int64_t putMark(const Mark& m);
  // Takes an event's mark away; false when it had none.
  bool removeMark(int64_t drive_id, uint64_t event_id);
  // Takes a stretch's (or any) mark away by its id; false when there is none.
  bool removeMark(int64_t mark_id);
  std::size_t pendingSamples() const { return pending_.size(); }
  std::size_t droppedSamples() const { return dropped_; }

  // --- reading -----------------------------------------------------------
  std::vector<Drive> drives() const;
  std::optional<Drive> drive(int64_t id) const;
  std::vector<Event> events(const EventFilter& f = {}) const;
  std::vector<TrajectorySample> trajectory(int64_t drive_id) const;
  // The odometer (m) at running time `t` (s), between the samples around
  // it (the first or last sample's outside them; 0 without samples). Two
  // lookups by the trajectory's key, not the drive's whole trajectory.
  double odometerAt(int64_t drive_id, double t) const;
  std::vector<Track> tracks(int64_t drive_id) const;
  // By drive, then time; every drive's when `drive_id` is not given.
  std::vector<Mark> marks(std::optional<int64_t> drive_id = std::nullopt) const;
  // In time order; every drive's when `drive_id` is not given.
  std::vector<Gap> gaps(std::optional<int64_t> drive_id = std::nullopt) const;
  Summary summary(std::optional<int64_t> drive_id = std::nullopt) const;
  // "ok" or what is wrong: SQLite's `PRAGMA integrity_check` and the foreign
  // keys; PostgreSQL enforces both itself, so there the server answering.
  std::string check() const;
  int schemaVersion() const;

 private:
  void requireWritable() const;
  void clearPending();

  std::string path_;
  Mode mode_;
  std::unique_ptr<DiaryBackend> backend_;
  std::vector<std::pair<int64_t, TrajectorySample>> pending_;
  std::map<int64_t, DriveTotals> pending_totals_;
  std::size_t dropped_ = 0;
};

// Copies every drive of `from` into `into` (ppd-diary import: a car's diary
// into its fleet's, docs/fleet.md) with its trajectory, totals, events,
// tracks, clips, gaps and marks. A drive is the same drive when its vehicle,
// start wall time and source are: one imported before (in part or whole)
// is completed, not copied again, so importing twice leaves the rows of
// once. Drives without a vehicle or driver get `options`'. An event's
// `updates` counts its writes into `into`. Throws DiaryError.
struct ImportOptions {
  std::optional<std::string> vehicle, driver;
};
struct ImportResult {
  int drives_added = 0, drives_found = 0, events_added = 0;
};
ImportResult importDrives(const Diary& from, Diary& into, const ImportOptions& options = {});

// Exports (docs/diary.md). Times in seconds; wall-clock times as ISO 8601 UTC.
std::string eventsToJson(const std::vector<Event>& events);
std::string eventsToCsv(const std::vector<Event>& events);
struct DriveTrajectory {
  Drive drive;
  std::vector<TrajectorySample> samples;
};
// One FeatureCollection in local metres of each drive's frame (GeoJSON x = the
// drive frame's x, y = its z; no geographic reference): per drive the
// trajectory as a LineString, and each event as a Point at its start.
std::string trajectoryToGeoJson(const std::vector<DriveTrajectory>& drives, const std::vector<Event>& events);
// Unix ns -> "2026-12-14T12:21:19.500Z"; "" for kNoTime.
std::string isoUtc(int64_t wall_ns);

}  // namespace ppd::diary
