// The diary in one SQLite file (docs/diary.md): WAL journal,
// synchronous=FULL, the schema version in PRAGMA user_version.
#include "backend.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

namespace ppd::diary {

namespace {

// 'PPDD' in the file header, so that `file` and other tools can tell a diary
// from any SQLite database.
constexpr int kApplicationId = 0x50504444;

const char* const kSchema = R"sql(
CREATE TABLE drives (
  id INTEGER PRIMARY KEY,
  source_uri TEXT NOT NULL DEFAULT '',
  start_wall_ns INTEGER,             -- Unix time at running time 0, NULL if unknown
  wall_clock TEXT NOT NULL CHECK (wall_clock IN ('reference', 'system')),
  camera TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(camera)),
  duration REAL NOT NULL DEFAULT 0,  -- s of video seen
  distance REAL NOT NULL DEFAULT 0,  -- m travelled
  stopped REAL NOT NULL DEFAULT 0    -- s at a standstill
);
CREATE TABLE trajectory (
  drive_id INTEGER NOT NULL REFERENCES drives (id) ON DELETE CASCADE,
  t_ms INTEGER NOT NULL,             -- running time
  x_cm INTEGER NOT NULL,
  z_cm INTEGER NOT NULL,
  yaw_mrad INTEGER NOT NULL,
  speed_cms INTEGER NOT NULL,
  odometer_cm INTEGER NOT NULL,      -- travelled since the drive start
  stopped_ms INTEGER NOT NULL,       -- stood still since the drive start
  PRIMARY KEY (drive_id, t_ms)
) WITHOUT ROWID;
CREATE TABLE tracks (
  drive_id INTEGER NOT NULL REFERENCES drives (id) ON DELETE CASCADE,
  track_id INTEGER NOT NULL,
  object_class TEXT NOT NULL,
  vehicle_type TEXT NOT NULL,
  first_seen_ns INTEGER,
  last_seen_ns INTEGER,
  PRIMARY KEY (drive_id, track_id)
) WITHOUT ROWID;
CREATE TABLE track_samples (
  drive_id INTEGER NOT NULL,
  track_id INTEGER NOT NULL,
  t_ms INTEGER NOT NULL,
  world_x REAL NOT NULL,
  world_z REAL NOT NULL,
  PRIMARY KEY (drive_id, track_id, t_ms),
  FOREIGN KEY (drive_id, track_id) REFERENCES tracks (drive_id, track_id) ON DELETE CASCADE
) WITHOUT ROWID;
CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  drive_id INTEGER NOT NULL REFERENCES drives (id) ON DELETE CASCADE,
  event_id INTEGER NOT NULL,         -- the stream's id of the event
  type TEXT NOT NULL,
  complete INTEGER NOT NULL,
  updates INTEGER NOT NULL DEFAULT 1,
  start_running_ns INTEGER,
  end_running_ns INTEGER,
  start_stream_ns INTEGER,
  end_stream_ns INTEGER,
  start_wall_ns INTEGER,
  end_wall_ns INTEGER,
  confidence REAL NOT NULL,
  cause TEXT NOT NULL,
  mean_speed REAL NOT NULL,
  distance REAL NOT NULL,
  start_x REAL NOT NULL,
  start_z REAL NOT NULL,
  end_x REAL NOT NULL,
  end_z REAL NOT NULL,
  stop_distance REAL NOT NULL,
  peak_deceleration REAL NOT NULL,
  UNIQUE (drive_id, event_id)
);
CREATE INDEX events_by_type ON events (type);
CREATE INDEX events_by_wall ON events (start_wall_ns);
CREATE TABLE event_actors (
  event_pk INTEGER NOT NULL REFERENCES events (id) ON DELETE CASCADE,
  ordinal INTEGER NOT NULL,
  track_id INTEGER NOT NULL,
  PRIMARY KEY (event_pk, ordinal)
) WITHOUT ROWID;
CREATE TABLE clips (
  id INTEGER PRIMARY KEY,
  event_pk INTEGER NOT NULL REFERENCES events (id) ON DELETE CASCADE,
  path TEXT NOT NULL,
  start_stream_ns INTEGER,
  end_stream_ns INTEGER,
  UNIQUE (event_pk, path)
);
)sql";

// Version 2: stretches of a drive without video (docs/diary.md).
const char* const kGapsSchema = R"sql(
CREATE TABLE gaps (
  id INTEGER PRIMARY KEY,
  drive_id INTEGER NOT NULL REFERENCES drives (id) ON DELETE CASCADE,
  start_running_ns INTEGER NOT NULL,  -- the last frame before the gap
  end_running_ns INTEGER NOT NULL,    -- the first frame after it
  start_wall_ns INTEGER,
  end_wall_ns INTEGER,
  reason TEXT NOT NULL DEFAULT ''
);
CREATE INDEX gaps_by_drive ON gaps (drive_id, start_running_ns);
)sql";

// Version 3: the driver's review, one mark an event at most, and stretches
// the driver marked as events (no event_id; NULLs are distinct in UNIQUE).
const char* const kMarksSchema = R"sql(
CREATE TABLE marks (
  id INTEGER PRIMARY KEY,
  drive_id INTEGER NOT NULL REFERENCES drives (id) ON DELETE CASCADE,
  event_id INTEGER,                   -- the stream's id of the marked event; NULL for a stretch
  kind TEXT NOT NULL CHECK (kind IN ('reviewed', 'false-alarm', 'event')),
  event TEXT NOT NULL DEFAULT '',     -- a stretch's name
  start_running_ns INTEGER,           -- a stretch's interval
  end_running_ns INTEGER,
  marked_wall_ns INTEGER,
  UNIQUE (drive_id, event_id),
  CHECK ((event_id IS NULL) = (kind = 'event'))
);
)sql";

// Version 4: which car and who drove, for a diary that joins a fleet's
// (docs/fleet.md); NULL when the recorder was not told.
const char* const kVehiclesSchema = R"sql(
ALTER TABLE drives ADD COLUMN vehicle TEXT;
ALTER TABLE drives ADD COLUMN driver TEXT;
)sql";

DiaryError::Kind kindOf(int code) {
  switch (code & 0xff) {
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_AUTH:
      return DiaryError::Kind::ReadOnly;
    case SQLITE_FULL:
      return DiaryError::Kind::Full;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return DiaryError::Kind::Corrupt;
    case SQLITE_CANTOPEN:
      return DiaryError::Kind::CannotOpen;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return DiaryError::Kind::Busy;
    case SQLITE_IOERR:
      return DiaryError::Kind::Io;
    default:
      return DiaryError::Kind::Other;
  }
}

// Resets a statement however the scope is left, so that a reused statement
// never holds a read lock or stale bindings.
struct Reset {
  sqlite3_stmt* s;
  ~Reset() {
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
  }
};

void bindTime(sqlite3_stmt* s, int i, int64_t ns) {
  if (ns == kNoTime)
    sqlite3_bind_null(s, i);
  else
    sqlite3_bind_int64(s, i, ns);
}
void bindText(sqlite3_stmt* s, int i, const std::string& v) {
  sqlite3_bind_text(s, i, v.data(), int(v.size()), SQLITE_TRANSIENT);
}
void bindOptionalText(sqlite3_stmt* s, int i, const std::optional<std::string>& v) {
  if (v)
    bindText(s, i, *v);
  else
    sqlite3_bind_null(s, i);
}
// Named parameter, for the queries whose filters come and go.
int param(sqlite3_stmt* s, const char* name) { return sqlite3_bind_parameter_index(s, name); }

int64_t columnTime(sqlite3_stmt* s, int i) {
  return sqlite3_column_type(s, i) == SQLITE_NULL ? kNoTime : sqlite3_column_int64(s, i);
}
std::string columnText(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t ? std::string(reinterpret_cast<const char*>(t), std::size_t(sqlite3_column_bytes(s, i))) : std::string();
}

}  // namespace

class SqliteBackend : public DiaryBackend {
 public:
  SqliteBackend(const std::string& path, Diary::Mode mode, int64_t max_bytes);
  ~SqliteBackend() override;
  const std::string& name() const override { return path_; }

  int64_t beginDrive(const DriveInfo& info) override;
  void commit(const Pending& pending) override;
  void putEvent(const Event& e, const std::vector<Track>& actor_tracks, const Pending& pending) override;
  void addClip(int64_t drive_id, uint64_t event_id, const Clip& clip) override;
  void addGap(const Gap& gap, const Pending& pending) override;
  int64_t putMark(const Mark& m) override;
  bool removeMark(int64_t drive_id, uint64_t event_id) override;
  bool removeMark(int64_t mark_id) override;

  std::vector<Drive> drives() const override;
  std::optional<Drive> drive(int64_t id) const override;
  std::vector<Event> events(const EventFilter& f) const override;
  std::vector<TrajectorySample> trajectory(int64_t drive_id) const override;
  double odometerAt(int64_t drive_id, double t) const override;
  std::vector<Track> tracks(int64_t drive_id) const override;
  std::vector<Mark> marks(std::optional<int64_t> drive_id) const override;
  std::vector<Gap> gaps(std::optional<int64_t> drive_id) const override;
  Summary summary(std::optional<int64_t> drive_id) const override;
  std::string check() const override;
  int schemaVersion() const override;

 private:
  static constexpr int kSchemaVersion = Diary::kSchemaVersion;
  static constexpr int kBusyTimeoutMs = Diary::kBusyTimeoutMs;
  using Mode = Diary::Mode;

  void exec(const char* sql) const;
  // Reads the file without writing to it: its schema version (0: an empty
  // database); throws Corrupt or NewerSchema for a file this program must not
  // touch.
  int verifyFile() const;
  void createSchema();
  void prepareWriters();
  void writePending(const Pending& pending);
  // The drive's Unix time at running time 0 (kNoTime if unknown); throws
  // DiaryError (Other) when there is no such drive.
  int64_t driveStartWall(int64_t drive_id);
  // The drives' columns in readDrive's order (an older diary has no vehicles).
  std::string driveColumns() const;
  [[noreturn]] void fail(const std::string& doing) const;
  sqlite3_stmt* prepare(const std::string& sql) const;

  std::string path_;
  sqlite3* db_ = nullptr;
  // The write path's statements, prepared once and reset after each use.
  sqlite3_stmt* insert_drive_ = nullptr;
  sqlite3_stmt* insert_sample_ = nullptr;
  sqlite3_stmt* update_totals_ = nullptr;
  sqlite3_stmt* upsert_event_ = nullptr;
  sqlite3_stmt* event_pk_ = nullptr;
  sqlite3_stmt* drive_wall_ = nullptr;
  sqlite3_stmt* delete_actors_ = nullptr;
  sqlite3_stmt* insert_actor_ = nullptr;
  sqlite3_stmt* upsert_track_ = nullptr;
  sqlite3_stmt* insert_track_sample_ = nullptr;
  sqlite3_stmt* insert_clip_ = nullptr;
  sqlite3_stmt* insert_gap_ = nullptr;
};

std::unique_ptr<DiaryBackend> openSqlite(const std::string& path, Diary::Mode mode, int64_t max_bytes) {
  return std::make_unique<SqliteBackend>(path, mode, max_bytes);
}

SqliteBackend::SqliteBackend(const std::string& path, Diary::Mode mode, int64_t max_bytes) : path_(path) {
  // SQLite opens a folder and fails on the first read with "disk I/O error".
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw DiaryError(DiaryError::Kind::Io, path + " is a folder, not a diary file (for example " +
                                               (std::filesystem::path(path) / "diary.db").string() + ")");
  const int flags = mode == Mode::ReadOnly ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw DiaryError(kindOf(rc), "cannot open the diary " + path + ": " + msg);
  }
  sqlite3_extended_result_codes(db_, 1);
  try {
    // A reader (ppd-diary, the viewer) and the sink may meet: wait for each
    // other's short transactions rather than fail.
    sqlite3_busy_timeout(db_, kBusyTimeoutMs);
    // What the file is, read before anything is written to it: a file that
    // is not a diary, or one of a newer schema, is refused as it was found
    // (setting WAL mode alone would rewrite its header).
    const int found = verifyFile();
    if (mode == Mode::ReadWrite) {
      sqlite3_stmt* wal = prepare("PRAGMA journal_mode = WAL");
      {
        Reset r{wal};
        // Two writers opening a new file at once both read it, then both
        // want it alone to switch it to WAL: SQLite answers one of them BUSY
        // at once (its busy handler would wait forever), so that one waits
        // here for the other's switch, up to the usual busy timeout.
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(kBusyTimeoutMs);
        int rc;
        while ((rc = sqlite3_step(wal)) != SQLITE_ROW && (rc & 0xff) == SQLITE_BUSY &&
               std::chrono::steady_clock::now() < give_up) {
          sqlite3_reset(wal);
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        if (rc != SQLITE_ROW) fail("setting WAL mode");
        if (columnText(wal, 0) != "wal")
          throw DiaryError(DiaryError::Kind::Io, path + ": the file system does not allow WAL mode (journal " +
                                                      columnText(wal, 0) + ")");
      }
      sqlite3_finalize(wal);
      // FULL: each commit is on the disk before it returns, so a power cut
      // keeps the last event too. Commits come once per event and every few
      // seconds, so the fsyncs cost nothing a drive would notice.
      exec("PRAGMA synchronous = FULL");
      exec("PRAGMA foreign_keys = ON");
      if (max_bytes > 0) {
        const int64_t pages = std::max<int64_t>(1, max_bytes / 4096);
        exec(("PRAGMA max_page_count = " + std::to_string(pages)).c_str());
      }
      // A diary of this version needs no write to open: a second writer
      // (another camera's pipeline) does not queue behind the first here.
      if (found != kSchemaVersion) {
        exec("BEGIN IMMEDIATE");
        try {
          createSchema();
          exec("COMMIT");
        } catch (...) {
          sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
          throw;
        }
      }
      prepareWriters();
    } else if (found == 0) {
      throw DiaryError(DiaryError::Kind::Corrupt, path + " is not a ppd diary (an empty database)");
    }
  } catch (...) {
    for (sqlite3_stmt* s : {insert_drive_, insert_sample_, update_totals_, upsert_event_, event_pk_, drive_wall_,
                            delete_actors_, insert_actor_, upsert_track_, insert_track_sample_, insert_clip_,
                            insert_gap_})
      sqlite3_finalize(s);
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

SqliteBackend::~SqliteBackend() {
  if (!db_) return;
  for (sqlite3_stmt* s : {insert_drive_, insert_sample_, update_totals_, upsert_event_, event_pk_, drive_wall_,
                          delete_actors_, insert_actor_, upsert_track_, insert_track_sample_, insert_clip_,
                          insert_gap_})
    sqlite3_finalize(s);
  sqlite3_close(db_);
}

void SqliteBackend::fail(const std::string& doing) const {
  const int code = sqlite3_extended_errcode(db_);
  throw DiaryError(kindOf(code), path_ + ": " + doing + ": " + sqlite3_errmsg(db_));
}

void SqliteBackend::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "";
    sqlite3_free(err);
    const int code = sqlite3_extended_errcode(db_);
    throw DiaryError(kindOf(code), path_ + ": " + msg);
  }
}

sqlite3_stmt* SqliteBackend::prepare(const std::string& sql) const {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), int(sql.size()), &s, nullptr) != SQLITE_OK) fail("preparing a statement");
  return s;
}

int SqliteBackend::verifyFile() const {
  // The first read of the file: garbage fails here (SQLITE_NOTADB), and so
  // does a truncated diary (its header counts more pages than the file has).
  int tables = 0;
  {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db_, "SELECT count(*) FROM sqlite_schema", -1, &s, nullptr) != SQLITE_OK)
      fail("reading the file");
    const int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) tables = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    if (rc != SQLITE_ROW) fail("reading the file");
  }
  const int v = schemaVersion();
  int app = 0;
  {
    sqlite3_stmt* s = prepare("PRAGMA application_id");
    if (sqlite3_step(s) == SQLITE_ROW) app = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
  }
  if ((v == 0 && tables > 0) || (v > 0 && app != kApplicationId))
    throw DiaryError(DiaryError::Kind::Corrupt, path_ + " is an SQLite database but not a ppd diary");
  if (v < 0)
    throw DiaryError(DiaryError::Kind::Corrupt, path_ + ": diary schema " + std::to_string(v) +
                                                    " is no version ppd ever wrote; the file is left as it is");
  if (v > kSchemaVersion)
    throw DiaryError(DiaryError::Kind::NewerSchema,
                     path_ + ": diary schema " + std::to_string(v) + " is newer than this program knows (" +
                         std::to_string(kSchemaVersion) + "); the file is left as it is");
  if (v > 0) {
    // Every table this version has: a diary whose schema was damaged fails
    // here, not on the first event.
    sqlite3_stmt* s = prepare(
        "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name IN ('drives', 'trajectory', 'tracks', "
        "'track_samples', 'events', 'event_actors', 'clips')");
    int ours = 0;
    if (sqlite3_step(s) == SQLITE_ROW) ours = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    if (ours != 7) throw DiaryError(DiaryError::Kind::Corrupt, path_ + ": the diary's tables are damaged or missing");
  }
  return v;
}

int SqliteBackend::schemaVersion() const {
  sqlite3_stmt* s = prepare("PRAGMA user_version");
  int v = 0;
  if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int(s, 0);
  const int rc = sqlite3_finalize(s);
  if (rc != SQLITE_OK) fail("reading the schema version");
  return v;
}

void SqliteBackend::createSchema() {
  const int v = schemaVersion();
  if (v > kSchemaVersion)
    throw DiaryError(DiaryError::Kind::NewerSchema, path_ + ": diary schema " + std::to_string(v) +
                                                        " is newer than this program writes (" +
                                                        std::to_string(kSchemaVersion) + ")");
  if (v == kSchemaVersion) return;
  if (v == 0) {
    // A new file, or a database that is not ours.
    sqlite3_stmt* s = prepare("SELECT count(*) FROM sqlite_schema");
    int tables = 0;
    if (sqlite3_step(s) == SQLITE_ROW) tables = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    if (tables > 0) throw DiaryError(DiaryError::Kind::Corrupt, path_ + " is an SQLite database but not a ppd diary");
    exec(kSchema);
    exec(("PRAGMA application_id = " + std::to_string(kApplicationId)).c_str());
  }
  // Migrations, each from the version before; in the caller's transaction.
  if (v < 2) exec(kGapsSchema);
  if (v < 3) exec(kMarksSchema);
  if (v < 4) exec(kVehiclesSchema);
  exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
}

void SqliteBackend::prepareWriters() {
  insert_drive_ = prepare(
      "INSERT INTO drives (source_uri, start_wall_ns, wall_clock, camera, vehicle, driver) VALUES (?, ?, ?, ?, ?, ?)");
  insert_sample_ = prepare(
      "INSERT OR REPLACE INTO trajectory (drive_id, t_ms, x_cm, z_cm, yaw_mrad, speed_cms, odometer_cm, stopped_ms) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  update_totals_ = prepare("UPDATE drives SET duration = ?, distance = ?, stopped = ? WHERE id = ?");
  upsert_event_ = prepare(
      "INSERT INTO events (drive_id, event_id, type, complete, start_running_ns, end_running_ns, start_stream_ns, "
      "end_stream_ns, start_wall_ns, end_wall_ns, confidence, cause, mean_speed, distance, start_x, start_z, end_x, "
      "end_z, stop_distance, peak_deceleration) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, "
      "?15, ?16, ?17, ?18, ?19, ?20) "
      "ON CONFLICT (drive_id, event_id) DO UPDATE SET type = excluded.type, complete = excluded.complete, "
      "start_running_ns = excluded.start_running_ns, end_running_ns = excluded.end_running_ns, "
      "start_stream_ns = excluded.start_stream_ns, end_stream_ns = excluded.end_stream_ns, "
      "start_wall_ns = excluded.start_wall_ns, end_wall_ns = excluded.end_wall_ns, "
      "confidence = excluded.confidence, cause = excluded.cause, mean_speed = excluded.mean_speed, "
      "distance = excluded.distance, start_x = excluded.start_x, start_z = excluded.start_z, "
      "end_x = excluded.end_x, end_z = excluded.end_z, stop_distance = excluded.stop_distance, "
      "peak_deceleration = excluded.peak_deceleration, updates = updates + 1 "
      "RETURNING id");
  event_pk_ = prepare("SELECT id FROM events WHERE drive_id = ? AND event_id = ?");
  drive_wall_ = prepare("SELECT start_wall_ns FROM drives WHERE id = ?");
  delete_actors_ = prepare("DELETE FROM event_actors WHERE event_pk = ?");
  insert_actor_ = prepare("INSERT INTO event_actors (event_pk, ordinal, track_id) VALUES (?, ?, ?)");
  upsert_track_ = prepare(
      "INSERT INTO tracks (drive_id, track_id, object_class, vehicle_type, first_seen_ns, last_seen_ns) "
      "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (drive_id, track_id) DO UPDATE SET "
      "object_class = excluded.object_class, vehicle_type = excluded.vehicle_type, "
      "first_seen_ns = coalesce(first_seen_ns, excluded.first_seen_ns), last_seen_ns = excluded.last_seen_ns");
  insert_track_sample_ = prepare(
      "INSERT OR REPLACE INTO track_samples (drive_id, track_id, t_ms, world_x, world_z) VALUES (?, ?, ?, ?, ?)");
  insert_clip_ = prepare(
      "INSERT INTO clips (event_pk, path, start_stream_ns, end_stream_ns) VALUES (?, ?, ?, ?) "
      "ON CONFLICT (event_pk, path) DO UPDATE SET start_stream_ns = excluded.start_stream_ns, "
      "end_stream_ns = excluded.end_stream_ns");
  insert_gap_ = prepare(
      "INSERT INTO gaps (drive_id, start_running_ns, end_running_ns, start_wall_ns, end_wall_ns, reason) "
      "VALUES (?1, ?2, ?3, ?4 + ?2, ?4 + ?3, ?5)");
}

namespace {

// BEGIN IMMEDIATE now, ROLLBACK unless commit() was reached: a failed write
// leaves the file as the last commit left it.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::function<void(const char*)>& exec) : db_(db) { exec("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit(const std::function<void(const char*)>& exec) {
    exec("COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

}  // namespace

int64_t SqliteBackend::beginDrive(const DriveInfo& info) {
  Reset r{insert_drive_};
  bindText(insert_drive_, 1, info.source_uri);
  bindTime(insert_drive_, 2, info.start_wall_ns);
  bindText(insert_drive_, 3, info.wall_clock);
  bindText(insert_drive_, 4, info.camera_json.empty() ? std::string("{}") : info.camera_json);
  bindOptionalText(insert_drive_, 5, info.vehicle);
  bindOptionalText(insert_drive_, 6, info.driver);
  if (sqlite3_step(insert_drive_) != SQLITE_DONE) fail("adding a drive");
  return sqlite3_last_insert_rowid(db_);
}

void SqliteBackend::writePending(const Pending& pending) {
  for (const auto& [drive, s] : pending.samples) {
    Reset r{insert_sample_};
    sqlite3_bind_int64(insert_sample_, 1, drive);
    sqlite3_bind_int64(insert_sample_, 2, scaled(s.t, 1000));
    sqlite3_bind_int64(insert_sample_, 3, scaled(s.x, 100));
    sqlite3_bind_int64(insert_sample_, 4, scaled(s.z, 100));
    sqlite3_bind_int64(insert_sample_, 5, scaled(s.yaw, 1000));
    sqlite3_bind_int64(insert_sample_, 6, scaled(s.speed, 100));
    sqlite3_bind_int64(insert_sample_, 7, scaled(s.odometer, 100));
    sqlite3_bind_int64(insert_sample_, 8, scaled(s.stopped, 1000));
    if (sqlite3_step(insert_sample_) != SQLITE_DONE) fail("writing the trajectory");
  }
  for (const auto& [drive, t] : pending.totals) {
    Reset r{update_totals_};
    sqlite3_bind_double(update_totals_, 1, t.duration);
    sqlite3_bind_double(update_totals_, 2, t.distance);
    sqlite3_bind_double(update_totals_, 3, t.stopped);
    sqlite3_bind_int64(update_totals_, 4, drive);
    if (sqlite3_step(update_totals_) != SQLITE_DONE) fail("writing the drive's totals");
  }
}

void SqliteBackend::commit(const Pending& pending) {
  auto run = [this](const char* sql) { exec(sql); };
  Transaction tx(db_, run);
  writePending(pending);
  tx.commit(run);
}

int64_t SqliteBackend::driveStartWall(int64_t drive_id) {
  Reset r{drive_wall_};
  sqlite3_bind_int64(drive_wall_, 1, drive_id);
  const int rc = sqlite3_step(drive_wall_);
  if (rc == SQLITE_DONE) throw DiaryError(DiaryError::Kind::Other, path_ + ": no drive " + std::to_string(drive_id));
  if (rc != SQLITE_ROW) fail("reading the drive");
  return columnTime(drive_wall_, 0);
}

void SqliteBackend::putEvent(const Event& e, const std::vector<Track>& actor_tracks, const Pending& pending) {
  auto run = [this](const char* sql) { exec(sql); };
  Transaction tx(db_, run);
  writePending(pending);

  const int64_t start_wall = driveStartWall(e.drive_id);
  auto wall = [&](int64_t running) { return start_wall == kNoTime || running == kNoTime ? kNoTime : start_wall + running; };

  int64_t pk = 0;
  {
    sqlite3_stmt* s = upsert_event_;
    Reset r{s};
    sqlite3_bind_int64(s, 1, e.drive_id);
    sqlite3_bind_int64(s, 2, int64_t(e.event_id));
    bindText(s, 3, e.type);
    sqlite3_bind_int(s, 4, e.complete ? 1 : 0);
    bindTime(s, 5, e.start_running_ns);
    bindTime(s, 6, e.end_running_ns);
    bindTime(s, 7, e.start_stream_ns);
    bindTime(s, 8, e.end_stream_ns);
    bindTime(s, 9, e.start_wall_ns != kNoTime ? e.start_wall_ns : wall(e.start_running_ns));
    bindTime(s, 10, e.end_wall_ns != kNoTime ? e.end_wall_ns : wall(e.end_running_ns));
    sqlite3_bind_double(s, 11, e.confidence);
    bindText(s, 12, e.cause);
    sqlite3_bind_double(s, 13, e.mean_speed);
    sqlite3_bind_double(s, 14, e.distance);
    sqlite3_bind_double(s, 15, e.start_x);
    sqlite3_bind_double(s, 16, e.start_z);
    sqlite3_bind_double(s, 17, e.end_x);
    sqlite3_bind_double(s, 18, e.end_z);
    sqlite3_bind_double(s, 19, e.stop_distance);
    sqlite3_bind_double(s, 20, e.peak_deceleration);
    if (sqlite3_step(s) != SQLITE_ROW) fail("writing an event");
    pk = sqlite3_column_int64(s, 0);
    if (sqlite3_step(s) != SQLITE_DONE) fail("writing an event");
  }
  {
    Reset r{delete_actors_};
    sqlite3_bind_int64(delete_actors_, 1, pk);
    if (sqlite3_step(delete_actors_) != SQLITE_DONE) fail("replacing an event's actors");
  }
  for (std::size_t i = 0; i < e.actors.size(); i++) {
    Reset r{insert_actor_};
    sqlite3_bind_int64(insert_actor_, 1, pk);
    sqlite3_bind_int(insert_actor_, 2, int(i));
    sqlite3_bind_int64(insert_actor_, 3, int64_t(e.actors[i]));
    if (sqlite3_step(insert_actor_) != SQLITE_DONE) fail("writing an event's actors");
  }
  for (const Track& t : actor_tracks) {
    {
      Reset r{upsert_track_};
      sqlite3_bind_int64(upsert_track_, 1, e.drive_id);
      sqlite3_bind_int64(upsert_track_, 2, int64_t(t.track_id));
      bindText(upsert_track_, 3, t.object_class);
      bindText(upsert_track_, 4, t.vehicle_type);
      bindTime(upsert_track_, 5, t.first_seen_ns);
      bindTime(upsert_track_, 6, t.last_seen_ns);
      if (sqlite3_step(upsert_track_) != SQLITE_DONE) fail("writing a track");
    }
    for (const TrackSample& ts : t.samples) {
      Reset r{insert_track_sample_};
      sqlite3_bind_int64(insert_track_sample_, 1, e.drive_id);
      sqlite3_bind_int64(insert_track_sample_, 2, int64_t(t.track_id));
      sqlite3_bind_int64(insert_track_sample_, 3, scaled(ts.t, 1000));
      sqlite3_bind_double(insert_track_sample_, 4, ts.world_x);
      sqlite3_bind_double(insert_track_sample_, 5, ts.world_z);
      if (sqlite3_step(insert_track_sample_) != SQLITE_DONE) fail("writing a track's path");
    }
  }
  tx.commit(run);
}

void SqliteBackend::addClip(int64_t drive_id, uint64_t event_id, const Clip& clip) {
  auto run = [this](const char* sql) { exec(sql); };
  Transaction tx(db_, run);
  int64_t pk = 0;
  {
    Reset r{event_pk_};
    sqlite3_bind_int64(event_pk_, 1, drive_id);
    sqlite3_bind_int64(event_pk_, 2, int64_t(event_id));
    const int rc = sqlite3_step(event_pk_);
    if (rc == SQLITE_DONE)
      throw DiaryError(DiaryError::Kind::Other, path_ + ": drive " + std::to_string(drive_id) + " has no event " +
                                                    std::to_string(event_id) + " for the clip " + clip.path);
    if (rc != SQLITE_ROW) fail("finding a clip's event");
    pk = sqlite3_column_int64(event_pk_, 0);
  }
  {
    Reset r{insert_clip_};
    sqlite3_bind_int64(insert_clip_, 1, pk);
    bindText(insert_clip_, 2, clip.path);
    bindTime(insert_clip_, 3, clip.start_stream_ns);
    bindTime(insert_clip_, 4, clip.end_stream_ns);
    if (sqlite3_step(insert_clip_) != SQLITE_DONE) fail("writing a clip");
  }
  tx.commit(run);
}

void SqliteBackend::addGap(const Gap& g, const Pending& pending) {
  auto run = [this](const char* sql) { exec(sql); };
  Transaction tx(db_, run);
  writePending(pending);
  const int64_t start_wall = driveStartWall(g.drive_id);
  {
    Reset r{insert_gap_};
    sqlite3_bind_int64(insert_gap_, 1, g.drive_id);
    sqlite3_bind_int64(insert_gap_, 2, std::max<int64_t>(0, g.start_running_ns));
    sqlite3_bind_int64(insert_gap_, 3, std::max<int64_t>(0, g.end_running_ns));
    bindTime(insert_gap_, 4, start_wall);  // NULL wall times when the start is unknown
    bindText(insert_gap_, 5, g.reason);
    if (sqlite3_step(insert_gap_) != SQLITE_DONE) fail("writing a gap");
  }
  tx.commit(run);
}

// --- reading ---------------------------------------------------------------

namespace {

// A statement prepared for one query and finalized when it goes.
struct Query {
  sqlite3_stmt* s;
  ~Query() { sqlite3_finalize(s); }
};

Drive readDrive(sqlite3_stmt* s) {
  Drive d;
  d.id = sqlite3_column_int64(s, 0);
  d.info.source_uri = columnText(s, 1);
  d.info.start_wall_ns = columnTime(s, 2);
  d.info.wall_clock = columnText(s, 3);
  d.info.camera_json = columnText(s, 4);
  d.totals.duration = sqlite3_column_double(s, 5);
  d.totals.distance = sqlite3_column_double(s, 6);
  d.totals.stopped = sqlite3_column_double(s, 7);
  if (sqlite3_column_type(s, 8) != SQLITE_NULL) d.info.vehicle = columnText(s, 8);
  if (sqlite3_column_type(s, 9) != SQLITE_NULL) d.info.driver = columnText(s, 9);
  return d;
}

}  // namespace

std::string SqliteBackend::driveColumns() const {
  // A diary before version 4 opened read-only: no car, no driver.
  return std::string("SELECT id, source_uri, start_wall_ns, wall_clock, camera, duration, distance, stopped, ") +
         (schemaVersion() < 4 ? "NULL, NULL" : "vehicle, driver") + " FROM drives";
}

int64_t SqliteBackend::putMark(const Mark& m) {
  const bool stretch = !m.event_id;
  auto run = [this](const char* sql) { exec(sql); };
  Transaction tx(db_, run);
  if (stretch) {
    driveStartWall(m.drive_id);  // throws for a drive the diary does not have
  } else {
    Reset r{event_pk_};
    sqlite3_bind_int64(event_pk_, 1, m.drive_id);
    sqlite3_bind_int64(event_pk_, 2, int64_t(*m.event_id));
    const int rc = sqlite3_step(event_pk_);
    if (rc == SQLITE_DONE)
      throw DiaryError(DiaryError::Kind::Other, path_ + ": drive " + std::to_string(m.drive_id) + " has no event " +
                                                    std::to_string(*m.event_id) + " to mark");
    if (rc != SQLITE_ROW) fail("finding the marked event");
  }
  Query q{prepare(
      "INSERT INTO marks (drive_id, event_id, kind, event, start_running_ns, end_running_ns, marked_wall_ns) "
      "VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT (drive_id, event_id) DO UPDATE SET kind = excluded.kind, "
      "marked_wall_ns = excluded.marked_wall_ns RETURNING id")};
  sqlite3_bind_int64(q.s, 1, m.drive_id);
  if (stretch)
    sqlite3_bind_null(q.s, 2);
  else
    sqlite3_bind_int64(q.s, 2, int64_t(*m.event_id));
  bindText(q.s, 3, m.kind);
  bindText(q.s, 4, stretch ? m.event : std::string());
  bindTime(q.s, 5, stretch ? m.start_running_ns : kNoTime);
  bindTime(q.s, 6, stretch ? m.end_running_ns : kNoTime);
  bindTime(q.s, 7, m.marked_wall_ns);
  if (sqlite3_step(q.s) != SQLITE_ROW) fail("writing a mark");
  const int64_t id = sqlite3_column_int64(q.s, 0);
  if (sqlite3_step(q.s) != SQLITE_DONE) fail("writing a mark");
  sqlite3_reset(q.s);
  tx.commit(run);
  return id;
}

bool SqliteBackend::removeMark(int64_t drive_id, uint64_t event_id) {
  Query q{prepare("DELETE FROM marks WHERE drive_id = ? AND event_id = ?")};
  sqlite3_bind_int64(q.s, 1, drive_id);
  sqlite3_bind_int64(q.s, 2, int64_t(event_id));
  if (sqlite3_step(q.s) != SQLITE_DONE) fail("removing a mark");
  return sqlite3_changes(db_) > 0;
}

bool SqliteBackend::removeMark(int64_t mark_id) {
  Query q{prepare("DELETE FROM marks WHERE id = ?")};
  sqlite3_bind_int64(q.s, 1, mark_id);
  if (sqlite3_step(q.s) != SQLITE_DONE) fail("removing a mark");
  return sqlite3_changes(db_) > 0;
}


std::vector<Drive> SqliteBackend::drives() const {
  Query q{prepare(driveColumns() + " ORDER BY id")};
  std::vector<Drive> out;
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) out.push_back(readDrive(q.s));
  if (rc != SQLITE_DONE) fail("listing the drives");
  return out;
}

std::optional<Drive> SqliteBackend::drive(int64_t id) const {
  Query q{prepare(driveColumns() + " WHERE id = ?")};
  sqlite3_bind_int64(q.s, 1, id);
  const int rc = sqlite3_step(q.s);
  if (rc == SQLITE_ROW) return readDrive(q.s);
  if (rc != SQLITE_DONE) fail("reading a drive");
  return std::nullopt;
}

std::vector<Event> SqliteBackend::events(const EventFilter& f) const {
  std::string sql =
      "SELECT id, drive_id, event_id, type, complete, updates, start_running_ns, end_running_ns, start_stream_ns, "
      "end_stream_ns, start_wall_ns, end_wall_ns, confidence, cause, mean_speed, distance, start_x, start_z, end_x, "
      "end_z, stop_distance, peak_deceleration FROM events AS e WHERE 1";
  if (f.type) sql += " AND type = :type";
  if (f.from_wall_ns) sql += " AND coalesce(end_wall_ns, start_wall_ns) >= :from";
  if (f.to_wall_ns) sql += " AND start_wall_ns <= :to";
  if (f.min_speed) sql += " AND mean_speed >= :min_speed";
  if (f.drive_id) sql += " AND drive_id = :drive";
  // Before version 4 no drive has a car.
  if (f.vehicle)
    sql += schemaVersion() < 4 ? " AND 0" : " AND drive_id IN (SELECT id FROM drives WHERE vehicle = :vehicle)";
  if (f.near)
    // Near the start, the end, or any trajectory sample in between.
    sql +=
        " AND ((start_x - :nx) * (start_x - :nx) + (start_z - :nz) * (start_z - :nz) <= :r2"
        " OR (end_x - :nx) * (end_x - :nx) + (end_z - :nz) * (end_z - :nz) <= :r2"
        " OR EXISTS (SELECT 1 FROM trajectory AS t WHERE t.drive_id = e.drive_id"
        " AND t.t_ms BETWEEN e.start_running_ns / 1000000 AND e.end_running_ns / 1000000"
        " AND (t.x_cm / 100.0 - :nx) * (t.x_cm / 100.0 - :nx) + (t.z_cm / 100.0 - :nz) * (t.z_cm / 100.0 - :nz)"
        " <= :r2))";
  sql += " ORDER BY drive_id, start_running_ns, event_id";
  Query q{prepare(sql)};
  if (f.type) bindText(q.s, param(q.s, ":type"), *f.type);
  if (f.from_wall_ns) sqlite3_bind_int64(q.s, param(q.s, ":from"), *f.from_wall_ns);
  if (f.to_wall_ns) sqlite3_bind_int64(q.s, param(q.s, ":to"), *f.to_wall_ns);
  if (f.min_speed) sqlite3_bind_double(q.s, param(q.s, ":min_speed"), *f.min_speed);
  if (f.drive_id) sqlite3_bind_int64(q.s, param(q.s, ":drive"), *f.drive_id);
  if (f.vehicle && param(q.s, ":vehicle") > 0) bindText(q.s, param(q.s, ":vehicle"), *f.vehicle);
  if (f.near) {
    sqlite3_bind_double(q.s, param(q.s, ":nx"), f.near->x);
    sqlite3_bind_double(q.s, param(q.s, ":nz"), f.near->z);
    sqlite3_bind_double(q.s, param(q.s, ":r2"), f.near->radius * f.near->radius);
  }
  std::vector<Event> out;
  std::vector<int64_t> pks;
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    Event e;
    pks.push_back(sqlite3_column_int64(q.s, 0));
    e.drive_id = sqlite3_column_int64(q.s, 1);
    e.event_id = uint64_t(sqlite3_column_int64(q.s, 2));
    e.type = columnText(q.s, 3);
    e.complete = sqlite3_column_int(q.s, 4) != 0;
    e.updates = sqlite3_column_int(q.s, 5);
    e.start_running_ns = columnTime(q.s, 6);
    e.end_running_ns = columnTime(q.s, 7);
    e.start_stream_ns = columnTime(q.s, 8);
    e.end_stream_ns = columnTime(q.s, 9);
    e.start_wall_ns = columnTime(q.s, 10);
    e.end_wall_ns = columnTime(q.s, 11);
    e.confidence = sqlite3_column_double(q.s, 12);
    e.cause = columnText(q.s, 13);
    e.mean_speed = sqlite3_column_double(q.s, 14);
    e.distance = sqlite3_column_double(q.s, 15);
    e.start_x = sqlite3_column_double(q.s, 16);
    e.start_z = sqlite3_column_double(q.s, 17);
    e.end_x = sqlite3_column_double(q.s, 18);
    e.end_z = sqlite3_column_double(q.s, 19);
    e.stop_distance = sqlite3_column_double(q.s, 20);
    e.peak_deceleration = sqlite3_column_double(q.s, 21);
    out.push_back(std::move(e));
  }
  if (rc != SQLITE_DONE) fail("searching the events");

  Query actors{prepare("SELECT track_id FROM event_actors WHERE event_pk = ? ORDER BY ordinal")};
  Query clips{prepare("SELECT path, start_stream_ns, end_stream_ns FROM clips WHERE event_pk = ? ORDER BY id")};
  for (std::size_t i = 0; i < out.size(); i++) {
    sqlite3_bind_int64(actors.s, 1, pks[i]);
    while ((rc = sqlite3_step(actors.s)) == SQLITE_ROW) out[i].actors.push_back(uint64_t(sqlite3_column_int64(actors.s, 0)));
    if (rc != SQLITE_DONE) fail("reading an event's actors");
    sqlite3_reset(actors.s);
    sqlite3_bind_int64(clips.s, 1, pks[i]);
    while ((rc = sqlite3_step(clips.s)) == SQLITE_ROW)
      out[i].clips.push_back({columnText(clips.s, 0), columnTime(clips.s, 1), columnTime(clips.s, 2)});
    if (rc != SQLITE_DONE) fail("reading an event's clips");
    sqlite3_reset(clips.s);
  }
  return out;
}

std::vector<TrajectorySample> SqliteBackend::trajectory(int64_t drive_id) const {
  Query q{prepare(
      "SELECT t_ms, x_cm, z_cm, yaw_mrad, speed_cms, odometer_cm, stopped_ms FROM trajectory WHERE drive_id = ? "
      "ORDER BY t_ms")};
  sqlite3_bind_int64(q.s, 1, drive_id);
  std::vector<TrajectorySample> out;
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    TrajectorySample s;
    s.t = sqlite3_column_int64(q.s, 0) / 1000.0;
    s.x = sqlite3_column_int64(q.s, 1) / 100.0;
    s.z = sqlite3_column_int64(q.s, 2) / 100.0;
    s.yaw = sqlite3_column_int64(q.s, 3) / 1000.0;
    s.speed = sqlite3_column_int64(q.s, 4) / 100.0;
    s.odometer = sqlite3_column_int64(q.s, 5) / 100.0;
    s.stopped = sqlite3_column_int64(q.s, 6) / 1000.0;
    out.push_back(s);
  }
  if (rc != SQLITE_DONE) fail("reading the trajectory");
  return out;
}

double SqliteBackend::odometerAt(int64_t drive_id, double t) const {
  const int64_t ms = std::llround(t * 1000);
  auto nearest = [&](const char* sql, int64_t* at, double* odometer) {
    Query q{prepare(sql)};
    sqlite3_bind_int64(q.s, 1, drive_id);
    sqlite3_bind_int64(q.s, 2, ms);
    const int rc = sqlite3_step(q.s);
    if (rc == SQLITE_ROW) {
      *at = sqlite3_column_int64(q.s, 0);
      *odometer = sqlite3_column_int64(q.s, 1) / 100.0;
      return true;
    }
    if (rc != SQLITE_DONE) fail("reading the trajectory");
    return false;
  };
  int64_t t0 = 0, t1 = 0;
  double d0 = 0, d1 = 0;
  const bool before = nearest("SELECT t_ms, odometer_cm FROM trajectory WHERE drive_id = ? AND t_ms <= ? "
                              "ORDER BY t_ms DESC LIMIT 1", &t0, &d0);
  const bool after = nearest("SELECT t_ms, odometer_cm FROM trajectory WHERE drive_id = ? AND t_ms > ? "
                             "ORDER BY t_ms LIMIT 1", &t1, &d1);
  if (before && after) return t1 > t0 ? d0 + (d1 - d0) * double(ms - t0) / double(t1 - t0) : d0;
  return before ? d0 : after ? d1 : 0;
}

std::vector<Track> SqliteBackend::tracks(int64_t drive_id) const {
  Query q{prepare(
      "SELECT track_id, object_class, vehicle_type, first_seen_ns, last_seen_ns FROM tracks WHERE drive_id = ? "
      "ORDER BY track_id")};
  Query path{prepare(
      "SELECT t_ms, world_x, world_z FROM track_samples WHERE drive_id = ? AND track_id = ? ORDER BY t_ms")};
  sqlite3_bind_int64(q.s, 1, drive_id);
  std::vector<Track> out;
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    Track t;
    t.track_id = uint64_t(sqlite3_column_int64(q.s, 0));
    t.object_class = columnText(q.s, 1);
    t.vehicle_type = columnText(q.s, 2);
    t.first_seen_ns = columnTime(q.s, 3);
    t.last_seen_ns = columnTime(q.s, 4);
    sqlite3_bind_int64(path.s, 1, drive_id);
    sqlite3_bind_int64(path.s, 2, int64_t(t.track_id));
    int prc;
    while ((prc = sqlite3_step(path.s)) == SQLITE_ROW)
      t.samples.push_back(
          {sqlite3_column_int64(path.s, 0) / 1000.0, sqlite3_column_double(path.s, 1), sqlite3_column_double(path.s, 2)});
    if (prc != SQLITE_DONE) fail("reading a track's path");
    sqlite3_reset(path.s);
    out.push_back(std::move(t));
  }
  if (rc != SQLITE_DONE) fail("reading the tracks");
  return out;
}

std::vector<Mark> SqliteBackend::marks(std::optional<int64_t> drive_id) const {
  std::vector<Mark> out;
  if (schemaVersion() < 3) return out;  // an older diary opened read-only
  // An event's mark reads back its type and interval.
  Query q{prepare(std::string(
                      "SELECT m.id, m.drive_id, m.event_id, m.kind, CASE WHEN m.event_id IS NULL THEN m.event ELSE "
                      "e.type END, coalesce(m.start_running_ns, e.start_running_ns), "
                      "coalesce(m.end_running_ns, e.end_running_ns), m.marked_wall_ns FROM marks AS m LEFT JOIN "
                      "events AS e ON e.drive_id = m.drive_id AND e.event_id = m.event_id") +
                  (drive_id ? " WHERE m.drive_id = ?" : "") +
                  " ORDER BY m.drive_id, coalesce(m.start_running_ns, e.start_running_ns), m.id")};
  if (drive_id) sqlite3_bind_int64(q.s, 1, *drive_id);
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    Mark m;
    m.id = sqlite3_column_int64(q.s, 0);
    m.drive_id = sqlite3_column_int64(q.s, 1);
    if (sqlite3_column_type(q.s, 2) != SQLITE_NULL) m.event_id = uint64_t(sqlite3_column_int64(q.s, 2));
    m.kind = columnText(q.s, 3);
    m.event = columnText(q.s, 4);
    m.start_running_ns = columnTime(q.s, 5);
    m.end_running_ns = columnTime(q.s, 6);
    m.marked_wall_ns = columnTime(q.s, 7);
    out.push_back(std::move(m));
  }
  if (rc != SQLITE_DONE) fail("reading the marks");
  return out;
}

std::vector<Gap> SqliteBackend::gaps(std::optional<int64_t> drive_id) const {
  std::vector<Gap> out;
  if (schemaVersion() < 2) return out;  // a version-1 diary opened read-only
  Query q{prepare(std::string("SELECT drive_id, start_running_ns, end_running_ns, start_wall_ns, end_wall_ns, reason "
                              "FROM gaps") +
                  (drive_id ? " WHERE drive_id = ?" : "") + " ORDER BY drive_id, start_running_ns")};
  if (drive_id) sqlite3_bind_int64(q.s, 1, *drive_id);
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    Gap g;
    g.drive_id = sqlite3_column_int64(q.s, 0);
    g.start_running_ns = columnTime(q.s, 1);
    g.end_running_ns = columnTime(q.s, 2);
    g.start_wall_ns = columnTime(q.s, 3);
    g.end_wall_ns = columnTime(q.s, 4);
    g.reason = columnText(q.s, 5);
    out.push_back(g);
  }
  if (rc != SQLITE_DONE) fail("reading the gaps");
  return out;
}

Summary SqliteBackend::summary(std::optional<int64_t> drive_id) const {
  Summary s;
  {
    Query q{prepare(std::string("SELECT count(*), total(duration), total(distance), total(stopped) FROM drives") +
                    (drive_id ? " WHERE id = ?" : ""))};
    if (drive_id) sqlite3_bind_int64(q.s, 1, *drive_id);
    if (sqlite3_step(q.s) != SQLITE_ROW) fail("summing the drives");
    s.drives = sqlite3_column_int(q.s, 0);
    s.duration = sqlite3_column_double(q.s, 1);
    s.distance = sqlite3_column_double(q.s, 2);
    s.stopped = sqlite3_column_double(q.s, 3);
  }
  Query q{prepare(std::string("SELECT type, count(*) FROM events") + (drive_id ? " WHERE drive_id = ?" : "") +
                  " GROUP BY type ORDER BY type")};
  if (drive_id) sqlite3_bind_int64(q.s, 1, *drive_id);
  int rc;
  while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
    const int n = sqlite3_column_int(q.s, 1);
    s.by_type[columnText(q.s, 0)] = n;
    s.events += n;
  }
  if (rc != SQLITE_DONE) fail("counting the events");
  return s;
}

std::string SqliteBackend::check() const {
  std::string problems;
  {
    Query q{prepare("PRAGMA integrity_check")};
    int rc;
    while ((rc = sqlite3_step(q.s)) == SQLITE_ROW) {
      const std::string line = columnText(q.s, 0);
      if (line != "ok") problems += line + "\n";
    }
    if (rc != SQLITE_DONE) fail("checking the file");
  }
  Query fk{prepare("PRAGMA foreign_key_check")};
  int rc;
  while ((rc = sqlite3_step(fk.s)) == SQLITE_ROW)
    problems += "foreign key broken in " + columnText(fk.s, 0) + " row " + std::to_string(sqlite3_column_int64(fk.s, 1)) + "\n";
  if (rc != SQLITE_DONE) fail("checking the foreign keys");
  return problems.empty() ? "ok" : problems;
}

}  // namespace ppd::diary
