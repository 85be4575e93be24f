// lib/diary: the schema and its version, events inserted and updated by id,
// every search filter, summary figures of a drive computed by hand, the
// exports read back, hostile strings stored verbatim, and storage failures
// as DiaryError values.
#include "diary_samples.hpp"
#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

using namespace ppd;
using namespace ppd::diary;
using ppd::test::kSecond;
using ppd::test::kStart;
using ppd::test::makeEvent;
namespace fs = std::filesystem;

namespace {

std::string freshPath(const std::string& name) { return ppd::test::freshDiaryPath(name); }

// One pragma or query's first column, through SQLite directly.
std::string rawQuery(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(s, 0);
    out = t ? reinterpret_cast<const char*>(t) : "";
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

void rawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

int64_t newDrive(Diary& d, const std::string& uri = "file:///drive.mp4") {
  DriveInfo info;
  info.source_uri = uri;
  info.start_wall_ns = kStart;
  info.wall_clock = "reference";
  info.camera_json = "{\"width\":1280,\"height\":720}";
  return d.beginDrive(info);
}

// A diary of one drive with one event, made into what a writer of schema
// `version` left by taking away what later versions added: `tables`, and
// from version 4 on the drives' vehicle and driver.
int64_t olderDiary(const std::string& path, int version, const std::string& tables = "") {
  int64_t drive;
  {
    Diary d(path);
    drive = newDrive(d);
    d.putEvent(makeEvent(drive, 1, "overtake", 1, 2, 10, 0, 0));
  }
  rawExec(path, tables + (tables.empty() ? "" : "; ") +
                    "ALTER TABLE drives DROP COLUMN vehicle; ALTER TABLE drives DROP COLUMN driver");
  rawExec(path, "PRAGMA user_version = " + std::to_string(version));
  return drive;
}

std::vector<uint64_t> ids(const std::vector<Event>& events) {
  std::vector<uint64_t> out;
  for (const Event& e : events) out.push_back(e.event_id);
  return out;
}

// RFC 4180 records (quoted fields with doubled quotes and line breaks).
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < text.size(); i++) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += text[++i];
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = was_quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\r') {
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  (void)was_quoted;
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

}  // namespace

TEST(Diary, NewFileHasTheSchemaVersionWalAndForeignKeys) {
  const std::string path = freshPath("diary.db");
  {
    Diary d(path);
    EXPECT_EQ(d.schemaVersion(), Diary::kSchemaVersion);
    EXPECT_EQ(d.check(), "ok");
  }
  EXPECT_EQ(rawQuery(path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(rawQuery(path, "PRAGMA user_version"), std::to_string(Diary::kSchemaVersion));
  EXPECT_EQ(rawQuery(path, "PRAGMA application_id"), std::to_string(0x50504444));
  for (const char* table :
       {"drives", "trajectory", "tracks", "track_samples", "events", "event_actors", "clips", "gaps", "marks"})
    EXPECT_EQ(rawQuery(path, std::string("SELECT count(*) FROM sqlite_schema WHERE name = '") + table + "'"), "1")
        << table;
  // Reopening keeps what is there and does not recreate anything.
  int64_t drive;
  {
    Diary d(path);
    drive = newDrive(d);
  }
  Diary again(path);
  ASSERT_EQ(again.drives().size(), 1u);
  EXPECT_EQ(again.drives()[0].id, drive);
  EXPECT_EQ(again.drives()[0].info.camera_json, "{\"width\":1280,\"height\":720}");
  // Foreign keys are enforced: an event of a drive that does not exist is refused.
  EXPECT_THROW(again.putEvent(makeEvent(drive + 10, 1, "overtake", 1, 2, 10, 0, 0)), DiaryError);
}

// Two cameras' pipelines started together on a diary that does not exist
// yet: both open it (one creates it, and one of the two switches it to WAL
// while the other waits) and both drives are there.
TEST(Diary, WritersOpeningANewFileAtOnceAllGetTheirDrive) {
  constexpr int kRounds = 40, kWriters = 3;
  for (int round = 0; round < kRounds; round++) {
    const std::string path = freshPath("diary.db");
    std::atomic<int> ready{0};
    std::vector<std::string> failures(kWriters);
    std::vector<std::thread> writers;
    for (int w = 0; w < kWriters; w++)
      writers.emplace_back([&, w] {
        ready++;
        while (ready < kWriters) std::this_thread::yield();  // start as one
        try {
          Diary d(path);
          newDrive(d, "file:///camera" + std::to_string(w) + ".mp4");
        } catch (const DiaryError& e) {
          failures[w] = e.what();
        }
      });
    for (std::thread& t : writers) t.join();
    for (int w = 0; w < kWriters; w++) ASSERT_EQ(failures[w], "") << "round " << round << ", writer " << w;
    Diary d(path, Diary::Mode::ReadOnly);
    ASSERT_EQ(d.drives().size(), std::size_t(kWriters)) << "round " << round;
    EXPECT_EQ(d.check(), "ok");
    fs::remove_all(fs::path(path).parent_path());
  }
}

TEST(Diary, GapsAreStoredWithWallTimesAndSummed) {
  const std::string path = freshPath("gaps.db");
  Diary d(path);
  const int64_t drive = newDrive(d);
  d.addSample(drive, {1.0, 0, 10, 0, 10, 10, 0});
  Gap g;
  g.drive_id = drive;
  g.start_running_ns = 20'000'000'000;
  g.end_running_ns = 32'500'000'000;
  g.reason = "no data for 5 s";
  d.addGap(g);
  g.start_running_ns = 50'000'000'000;
  g.end_running_ns = 61'000'000'000;
  d.addGap(g);
  EXPECT_EQ(d.pendingSamples(), 0u);  // the gap's transaction committed the samples
  const std::vector<Gap> gaps = d.gaps(drive);
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0].start_running_ns, 20'000'000'000);
  EXPECT_EQ(gaps[0].reason, "no data for 5 s");
  EXPECT_DOUBLE_EQ(gaps[0].seconds(), 12.5);
  EXPECT_EQ(gaps[1].start_wall_ns, kStart + 50'000'000'000);
  EXPECT_EQ(gaps[1].end_wall_ns, kStart + 61'000'000'000);
  EXPECT_TRUE(d.gaps(drive + 1).empty());
  const Summary s = d.summary(drive);
  EXPECT_EQ(s.gaps, 2);
  EXPECT_DOUBLE_EQ(s.gap_time, 23.5);
  EXPECT_EQ(d.trajectory(drive).size(), 1u);
}

TEST(Diary, AVersionOneDiaryIsReadWithoutGapsAndMigratedForWriting) {
  const std::string path = freshPath("v1.db");
  const int64_t drive = olderDiary(path, 1, "DROP TABLE gaps; DROP TABLE marks");
  {
    Diary reader(path, Diary::Mode::ReadOnly);
    EXPECT_EQ(reader.schemaVersion(), 1);
    EXPECT_TRUE(reader.gaps().empty());
    EXPECT_EQ(reader.summary().gaps, 0);
    EXPECT_EQ(reader.events().size(), 1u);
  }
  Diary writer(path);
  EXPECT_EQ(writer.schemaVersion(), Diary::kSchemaVersion);
  EXPECT_EQ(writer.events().size(), 1u);  // kept
  Gap g;
  g.drive_id = drive;
  g.start_running_ns = 1'000'000'000;
  g.end_running_ns = 2'000'000'000;
  writer.addGap(g);
  EXPECT_EQ(writer.gaps().size(), 1u);
  EXPECT_EQ(writer.check(), "ok");
}

// The viewer's review: one mark an event (a new one replaces it), stretches
// the driver marked as events, each read back with its type and interval;
// what cannot be a mark is refused and leaves nothing.
TEST(Diary, MarksAreOneAnEventAndStretchesAreNamed) {
  const std::string path = freshPath("marks.db");
  Diary d(path);
  const int64_t drive = newDrive(d);
  d.putEvent(makeEvent(drive, 1, "overtake", 10, 16, 15, 0, 100));
  d.putEvent(makeEvent(drive, 2, "sudden-stop-pedestrian", 30, 33, 8, 0, 300));
  Mark alarm;
  alarm.drive_id = drive;
  alarm.event_id = 2;
  alarm.kind = "reviewed";
  const int64_t first = d.putMark(alarm);
  alarm.kind = "false-alarm";
  EXPECT_EQ(d.putMark(alarm), first) << "a second mark of an event replaces the first";
  Mark stretch;
  stretch.drive_id = drive;
  stretch.kind = "event";
  stretch.event = "<b>pothole</b>";
  stretch.start_running_ns = 40 * kSecond;
  stretch.end_running_ns = 42 * kSecond;
  const int64_t pothole = d.putMark(stretch);
  std::vector<Mark> marks = d.marks();
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[0].kind, "false-alarm");
  EXPECT_EQ(marks[0].event_id.value_or(0), 2u);
  EXPECT_EQ(marks[0].event, "sudden-stop-pedestrian");
  EXPECT_EQ(marks[0].start_running_ns, 30 * kSecond);
  EXPECT_EQ(marks[0].end_running_ns, 33 * kSecond);
  EXPECT_GT(marks[0].marked_wall_ns, kStart);
  EXPECT_FALSE(marks[1].event_id);
  EXPECT_EQ(marks[1].event, "<b>pothole</b>");
  EXPECT_EQ(marks[1].id, pothole);

  Mark bad = alarm;
  bad.event_id = 99;
  EXPECT_THROW(d.putMark(bad), DiaryError) << "no such event";
  bad = alarm;
  bad.kind = "maybe";
  EXPECT_THROW(d.putMark(bad), DiaryError);
  bad = alarm;
  bad.kind = "event";
  EXPECT_THROW(d.putMark(bad), DiaryError) << "an event is reviewed or a false alarm";
  bad = stretch;
  bad.end_running_ns = bad.start_running_ns;
  EXPECT_THROW(d.putMark(bad), DiaryError);
  bad = stretch;
  bad.event = "";
  EXPECT_THROW(d.putMark(bad), DiaryError);
  bad = stretch;
  bad.drive_id = 9;
  EXPECT_THROW(d.putMark(bad), DiaryError);
  EXPECT_EQ(d.marks().size(), 2u);

  EXPECT_TRUE(d.removeMark(drive, 2));
  EXPECT_FALSE(d.removeMark(drive, 2));
  EXPECT_TRUE(d.removeMark(pothole));
  EXPECT_TRUE(d.marks().empty());
  EXPECT_EQ(d.check(), "ok");
  const Diary reader(path, Diary::Mode::ReadOnly);
  EXPECT_THROW(const_cast<Diary&>(reader).putMark(alarm), DiaryError);
}

// How far into its drive an event is, for the viewer's "1.1 km into the drive".
TEST(Diary, OdometerAtARunningTimeIsBetweenTheSamplesAroundIt) {
  const std::string path = freshPath("odometer.db");
  Diary d(path);
  const int64_t drive = newDrive(d);
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 3), 0) << "no samples";
  for (int i = 1; i <= 4; i++) d.addSample(drive, {i * 2.0, 0, 0, 0, 5, i * 10.0, 0});
  d.commit();
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 2), 10);
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 3), 15);
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 7.5), 37.5);
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 0), 10) << "before the first sample";
  EXPECT_DOUBLE_EQ(d.odometerAt(drive, 99), 40) << "after the last";
  EXPECT_DOUBLE_EQ(d.odometerAt(drive + 1, 3), 0) << "another drive's";
}

TEST(Diary, AVersionTwoDiaryIsReadWithoutMarksAndMigratedForWriting) {
  const std::string path = freshPath("v2.db");
  const int64_t drive = olderDiary(path, 2, "DROP TABLE marks");
  {
    Diary reader(path, Diary::Mode::ReadOnly);
    EXPECT_EQ(reader.schemaVersion(), 2);
    EXPECT_TRUE(reader.marks().empty());
    EXPECT_EQ(reader.events().size(), 1u);
  }
  Diary writer(path);
  EXPECT_EQ(writer.schemaVersion(), Diary::kSchemaVersion);
  Mark m;
  m.drive_id = drive;
  m.event_id = 1;
  m.kind = "false-alarm";
  writer.putMark(m);
  EXPECT_EQ(writer.marks().size(), 1u);
  EXPECT_EQ(writer.events().size(), 1u);
  EXPECT_EQ(writer.check(), "ok");
}

// A drive says which car and who drove when the recorder was told (a fleet's
// diary, docs/fleet.md), and nothing when it was not.
TEST(Diary, ADriveKeepsItsVehicleAndDriverWhenGiven) {
  const std::string path = freshPath("vehicles.db");
  Diary d(path);
  DriveInfo info;
  info.vehicle = "van-7";
  info.driver = "Zoë O'Neill";
  const int64_t told = d.beginDrive(info);
  const int64_t untold = newDrive(d);
  EXPECT_EQ(d.drive(told)->info.vehicle, std::optional<std::string>("van-7"));
  EXPECT_EQ(d.drive(told)->info.driver, std::optional<std::string>("Zoë O'Neill"));
  EXPECT_FALSE(d.drive(untold)->info.vehicle);
  EXPECT_FALSE(d.drive(untold)->info.driver);
  // The events of one car's drives.
  d.putEvent(makeEvent(told, 1, "overtake", 1, 2, 10, 0, 0));
  d.putEvent(makeEvent(untold, 1, "overtake", 1, 2, 10, 0, 0));
  d.putEvent(makeEvent(told, 2, "long-stopping", 5, 9, 0, 0, 20));
  EventFilter van;
  van.vehicle = "van-7";
  const std::vector<Event> vans = d.events(van);
  ASSERT_EQ(vans.size(), 2u);
  EXPECT_EQ(vans[0].drive_id, told);
  EXPECT_EQ(vans[1].drive_id, told);
  van.vehicle = "van-8";
  EXPECT_TRUE(d.events(van).empty());
}

// Version 3 had no vehicle or driver columns: read as drives of no known
// car, migrated (the columns added, the rows kept) when opened for writing.
TEST(Diary, AVersionThreeDiaryIsReadWithoutVehiclesAndMigratedForWriting) {
  const std::string path = freshPath("v3.db");
  const int64_t drive = olderDiary(path, 3);
  {
    Diary reader(path, Diary::Mode::ReadOnly);
    EXPECT_EQ(reader.schemaVersion(), 3);
    ASSERT_EQ(reader.drives().size(), 1u);
    EXPECT_FALSE(reader.drives()[0].info.vehicle);
    EXPECT_EQ(reader.drive(drive)->info.source_uri, "file:///drive.mp4");
    EventFilter car;
    car.vehicle = "car-2";
    EXPECT_TRUE(reader.events(car).empty());  // no drive of any car
  }
  Diary writer(path);
  EXPECT_EQ(writer.schemaVersion(), Diary::kSchemaVersion);
  DriveInfo info;
  info.vehicle = "car-2";
  const int64_t second = writer.beginDrive(info);
  EXPECT_EQ(writer.drive(second)->info.vehicle, std::optional<std::string>("car-2"));
  EXPECT_FALSE(writer.drive(drive)->info.vehicle);
  EXPECT_EQ(writer.events().size(), 1u);
  EXPECT_EQ(writer.check(), "ok");
}

// ppd-diary import between two files: a drive is matched by its car, start
// and source, so a second import adds nothing and another car's drive of
// the same time is not taken for it; drives that do not name their car get
// the one given.
TEST(Diary, ImportCopiesEachDriveOnceAndNamesItsCar) {
  const std::string from_path = freshPath("car.db"), into_path = freshPath("fleet.db");
  int64_t drive;
  {
    Diary car(from_path);
    drive = newDrive(car);
    for (int i = 0; i < 12000; i++) car.addSample(drive, {i * 0.5, 0.0, i * 2.0, 0.0, 4.0, i * 2.0, 0.0});
    car.setTotals(drive, {6000.0, 24000.0, 0.0});
    car.commit();
    Event e = makeEvent(drive, 1, "overtake", 10, 12, 14, 0, 20);
    e.actors = {5};
    Track t;
    t.track_id = 5;
    t.object_class = "vehicle";
    t.vehicle_type = "truck";
    t.samples = {{9.5, 1.0, 30.0}, {10.0, 1.2, 32.0}};
    car.putEvent(e, {t});
    car.addClip(drive, 1, {"clips/1.webm", 8 * kSecond, 14 * kSecond});
    Mark m;
    m.drive_id = drive;
    m.event_id = 1;
    m.kind = "reviewed";
    car.putMark(m);
  }
  {
    Diary fleet(into_path);
    DriveInfo other;  // another car's drive of the same moment and source
    other.source_uri = "file:///drive.mp4";
    other.start_wall_ns = kStart;
    other.wall_clock = "reference";
    other.vehicle = "van-1";
    fleet.beginDrive(other);
  }
  const Diary car(from_path, Diary::Mode::ReadOnly);
  for (int round = 0; round < 2; round++) {
    Diary fleet(into_path);
    const ImportResult r = importDrives(car, fleet, {std::string("van-2"), std::string("Ann")});
    EXPECT_EQ(r.drives_added, round == 0 ? 1 : 0) << round;
    EXPECT_EQ(r.events_added, round == 0 ? 1 : 0) << round;
    ASSERT_EQ(fleet.drives().size(), 2u);
    const Drive copied = fleet.drives()[1];
    EXPECT_EQ(copied.info.vehicle, std::optional<std::string>("van-2"));
    EXPECT_EQ(copied.info.driver, std::optional<std::string>("Ann"));
    EXPECT_DOUBLE_EQ(copied.totals.distance, 24000.0);
    EXPECT_EQ(fleet.trajectory(copied.id).size(), 12000u);  // more than the buffer holds between commits
    const std::vector<Event> events = fleet.events();
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].drive_id, copied.id);
    EXPECT_EQ(events[0].updates, 1);
    EXPECT_EQ(events[0].start_wall_ns, kStart + 10 * kSecond);
    ASSERT_EQ(events[0].clips.size(), 1u);
    ASSERT_EQ(fleet.tracks(copied.id).size(), 1u);
    EXPECT_EQ(fleet.tracks(copied.id)[0].samples.size(), 2u);
    ASSERT_EQ(fleet.marks().size(), 1u);
    EXPECT_EQ(fleet.marks()[0].kind, "reviewed");
    EXPECT_EQ(fleet.check(), "ok");
  }
}

TEST(Diary, RefusesNewerSchemasForeignDatabasesAndGarbage) {
  const std::string newer = freshPath("newer.db");
  { Diary d(newer); }
  rawExec(newer, "PRAGMA user_version = 99");
  try {
    Diary d(newer);
    FAIL() << "a newer schema was opened";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::NewerSchema) << e.what();
  }
  const std::string foreign = freshPath("foreign.db");
  rawExec(foreign, "CREATE TABLE songs (title TEXT)");
  try {
    Diary d(foreign);
    FAIL() << "someone else's database was taken for a diary";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::Corrupt) << e.what();
  }
  EXPECT_EQ(rawQuery(foreign, "SELECT count(*) FROM sqlite_schema"), "1");  // untouched
  const std::string garbage = freshPath("garbage.db");
  std::ofstream(garbage) << std::string(8192, 'x');
  try {
    Diary d(garbage);
    FAIL() << "garbage opened";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::Corrupt) << e.what();
  }
  try {
    Diary d("/proc/ppd-no-such-dir/diary.db");
    FAIL() << "opened in /proc";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::CannotOpen) << e.what();
  }
  try {
    Diary d(freshPath("missing.db"), Diary::Mode::ReadOnly);
    FAIL() << "a missing diary opened read-only";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::CannotOpen) << e.what();
  }
}

namespace {

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Opening `path` either way fails with `kind`, a message naming the file,
// and the file as it was, byte for byte.
void expectRefusedUntouched(const std::string& path, DiaryError::Kind kind, const std::string& what) {
  const std::string before = fileBytes(path);
  ASSERT_FALSE(before.empty()) << what;
  for (Diary::Mode mode : {Diary::Mode::ReadWrite, Diary::Mode::ReadOnly}) {
    try {
      Diary d(path, mode);
      ADD_FAILURE() << what << " was opened";
    } catch (const DiaryError& e) {
      EXPECT_EQ(int(e.kind()), int(kind)) << what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << what << ": " << e.what();
    }
    EXPECT_TRUE(fileBytes(path) == before) << what << " was changed by opening it "
                                           << (mode == Diary::Mode::ReadWrite ? "for writing" : "read-only");
  }
}

// A diary with a drive and `events` events, closed (its WAL folded in).
std::string diaryWithEvents(const std::string& name, int events) {
  const std::string path = freshPath(name);
  Diary d(path);
  const int64_t drive = newDrive(d);
  for (int i = 0; i < events; i++) d.putEvent(makeEvent(drive, uint64_t(i + 1), "long-stopping", i, i + 0.5, 3, i, 0));
  return path;
}

}  // namespace

// Files a diary must not touch: refused with a reason, left exactly as they were.
TEST(Diary, ABadFileIsRefusedAndLeftByteForByte) {
  // A diary of a newer version, in rollback-journal mode (WAL mode would be
  // a header change).
  const std::string newer = diaryWithEvents("newer.db", 3);
  rawExec(newer, "PRAGMA journal_mode = DELETE; PRAGMA user_version = " + std::to_string(Diary::kSchemaVersion + 1));
  expectRefusedUntouched(newer, DiaryError::Kind::NewerSchema, "a newer diary");
  // Someone else's database, and one that even has a schema version.
  const std::string foreign = freshPath("songs.db");
  rawExec(foreign, "CREATE TABLE songs (title TEXT); INSERT INTO songs VALUES ('a')");
  expectRefusedUntouched(foreign, DiaryError::Kind::Corrupt, "someone else's database");
  const std::string versioned = freshPath("versioned.db");
  rawExec(versioned, "CREATE TABLE songs (title TEXT); PRAGMA user_version = 2");
  expectRefusedUntouched(versioned, DiaryError::Kind::Corrupt, "someone else's database with user_version 2");
  // Random bytes.
  const std::string random = freshPath("random.db");
  {
    std::ofstream out(random, std::ios::binary);
    uint32_t x = 12345;
    for (int i = 0; i < 20000; i++) {
      x = x * 1664525u + 1013904223u;
      out.put(char(x >> 24));
    }
  }
  expectRefusedUntouched(random, DiaryError::Kind::Corrupt, "random bytes");
  // A diary cut short (a copy that did not finish).
  const std::string cut = diaryWithEvents("cut.db", 300);
  const auto size = fs::file_size(cut);
  ASSERT_GT(size, 3 * 4096u);
  fs::resize_file(cut, size / 2);
  expectRefusedUntouched(cut, DiaryError::Kind::Corrupt, "a truncated diary");
  // A diary whose tables were dropped.
  const std::string damaged = diaryWithEvents("damaged.db", 1);
  rawExec(damaged, "PRAGMA journal_mode = DELETE; DROP TABLE clips");
  expectRefusedUntouched(damaged, DiaryError::Kind::Corrupt, "a diary without its clips table");
  // A schema version no ppd wrote (user_version is a signed 32-bit field).
  const std::string negative = diaryWithEvents("negative.db", 1);
  rawExec(negative, "PRAGMA journal_mode = DELETE; PRAGMA user_version = -1");
  expectRefusedUntouched(negative, DiaryError::Kind::Corrupt, "a diary with schema version -1");
}

// A folder given for the diary says so, instead of SQLite's "disk I/O error".
TEST(Diary, AFolderIsNoDiaryAndSaysSo) {
  const std::string folder = freshPath("a-folder");
  fs::create_directories(folder);
  for (Diary::Mode mode : {Diary::Mode::ReadWrite, Diary::Mode::ReadOnly}) {
    try {
      Diary d(folder, mode);
      ADD_FAILURE() << "a folder was opened as a diary";
    } catch (const DiaryError& e) {
      EXPECT_NE(std::string(e.what()).find("is a folder"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(fs::is_empty(folder));
}

TEST(Diary, AnEventIsInsertedThenUpdatedByItsId) {
  Diary d(freshPath("diary.db"));
  const int64_t drive = newDrive(d);
  Event e = makeEvent(drive, 7, "long-stopping", 10, 20, 0.1, 1, 2);
  e.complete = false;
  e.actors = {3, 4};
  Track t3;
  t3.track_id = 3;
  t3.object_class = "vehicle";
  t3.vehicle_type = "car";
  t3.first_seen_ns = 9 * kSecond;
  t3.last_seen_ns = 20 * kSecond;
  t3.samples = {{9, 1, 30}, {9.5, 1, 31}};
  d.putEvent(e, {t3});
  e.complete = true;
  e.end_running_ns = 31 * kSecond;
  e.end_stream_ns = 31 * kSecond;
  e.actors = {4};
  t3.samples.push_back({10, 1, 32});
  d.putEvent(e, {t3});

  const std::vector<Event> got = d.events();
  ASSERT_EQ(got.size(), 1u);
  const Event& g = got[0];
  EXPECT_EQ(g.event_id, 7u);
  EXPECT_TRUE(g.complete);
  EXPECT_EQ(g.updates, 2);
  EXPECT_EQ(g.end_running_ns, 31 * kSecond);
  EXPECT_EQ(g.start_wall_ns, kStart + 10 * kSecond);  // from the drive's wall clock
  EXPECT_EQ(g.end_wall_ns, kStart + 31 * kSecond);
  EXPECT_EQ(g.actors, std::vector<uint64_t>{4});
  const std::vector<Track> tracks = d.tracks(drive);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].object_class, "vehicle");
  EXPECT_EQ(tracks[0].samples.size(), 3u);
  EXPECT_EQ(tracks[0].first_seen_ns, 9 * kSecond);

  // The same id in another drive is another event.
  const int64_t other = newDrive(d);
  d.putEvent(makeEvent(other, 7, "overtake", 1, 5, 12, 0, 0));
  EXPECT_EQ(d.events().size(), 2u);
  EXPECT_EQ(d.check(), "ok");
}

TEST(Diary, SamplesAreCommittedWithEachEventAndOnCommit) {
  const std::string path = freshPath("diary.db");
  Diary d(path);
  const int64_t drive = newDrive(d);
  for (int i = 0; i < 10; i++) d.addSample(drive, {i * 0.5, 0.0, i * 5.0, 0.0, 10.0, i * 5.0, 0.0});
  d.setTotals(drive, {4.5, 45, 0});
  EXPECT_EQ(d.pendingSamples(), 10u);
  {
    Diary reader(path, Diary::Mode::ReadOnly);
    EXPECT_TRUE(reader.trajectory(drive).empty());  // not yet committed
  }
  d.putEvent(makeEvent(drive, 1, "overtake", 1, 4, 10, 0, 10));
  EXPECT_EQ(d.pendingSamples(), 0u);
  {
    Diary reader(path, Diary::Mode::ReadOnly);
    const std::vector<TrajectorySample> t = reader.trajectory(drive);
    ASSERT_EQ(t.size(), 10u);
    EXPECT_DOUBLE_EQ(t[9].z, 45.0);
    EXPECT_DOUBLE_EQ(t[9].t, 4.5);
    EXPECT_DOUBLE_EQ(reader.drive(drive)->totals.distance, 45);
  }
  d.addSample(drive, {5.0, 0.01, 50.004, 0.1234, 10.0, 50.0, 0.25});
  d.commit();
  Diary reader(path, Diary::Mode::ReadOnly);
  const TrajectorySample last = reader.trajectory(drive).back();
  EXPECT_NEAR(last.x, 0.01, 1e-9);   // centimetres
  EXPECT_NEAR(last.z, 50.0, 1e-9);
  EXPECT_NEAR(last.yaw, 0.123, 1e-9);  // milliradians
  EXPECT_NEAR(last.stopped, 0.25, 1e-9);
}

TEST(Diary, SearchByTypeTimeSpeedPlaceAndDrive) {
  Diary d(freshPath("diary.db"));
  const int64_t a = newDrive(d), b = newDrive(d);
  // Drive a goes straight up z at 10 m/s; samples every 10 m.
  for (int i = 0; i <= 100; i++) d.addSample(a, {i * 1.0, 0.0, i * 10.0, 0.0, 10.0, i * 10.0, 0.0});
  d.putEvent(makeEvent(a, 1, "overtake", 10, 20, 10, 0, 100));              // passes z 100..200
  d.putEvent(makeEvent(a, 2, "sudden-stop-pedestrian", 50, 53, 4, 0, 500));  // z 500..512
  d.putEvent(makeEvent(a, 3, "overtake", 80, 90, 20, 0, 800));
  d.putEvent(makeEvent(b, 1, "overtake", 10, 15, 30, 0, 100));
  EXPECT_EQ(d.events().size(), 4u);

  EventFilter f;
  f.type = "overtake";
  EXPECT_EQ(d.events(f).size(), 3u);
  f.drive_id = a;
  EXPECT_EQ(ids(d.events(f)), (std::vector<uint64_t>{1, 3}));

  EventFilter speed;
  speed.min_speed = 15;
  EXPECT_EQ(d.events(speed).size(), 2u);  // a#3 (20 m/s), b#1 (30 m/s)

  EventFilter time;
  time.drive_id = a;
  time.from_wall_ns = kStart + 45 * kSecond;
  time.to_wall_ns = kStart + 85 * kSecond;  // overlaps #2 and #3
  EXPECT_EQ(ids(d.events(time)), (std::vector<uint64_t>{2, 3}));
  time.from_wall_ns = kStart + 52 * kSecond;  // inside #2: still overlaps it
  time.to_wall_ns = kStart + 60 * kSecond;
  EXPECT_EQ(ids(d.events(time)), (std::vector<uint64_t>{2}));

  EventFilter place;
  place.drive_id = a;
  place.near = Place{3, 150, 5};  // neither start (z 100) nor end (z 200), but the path between
  EXPECT_EQ(ids(d.events(place)), (std::vector<uint64_t>{1}));
  place.near = Place{0, 512, 1};  // the end of #2
  EXPECT_EQ(ids(d.events(place)), (std::vector<uint64_t>{2}));
  place.near = Place{50, 150, 5};
  EXPECT_TRUE(d.events(place).empty());
}

TEST(Diary, SummaryOfADriveComputedByHand) {
  Diary d(freshPath("diary.db"));
  // An hour: 36 km, 10 minutes of it stopped; 6 events of three types.
  const int64_t a = newDrive(d);
  d.setTotals(a, {3600, 36000, 600});
  for (uint64_t i = 1; i <= 3; i++) d.putEvent(makeEvent(a, i, "overtake", i * 100.0, i * 100.0 + 5, 12, 0, 0));
  for (uint64_t i = 4; i <= 5; i++) d.putEvent(makeEvent(a, i, "long-stopping", i * 100.0, i * 100.0 + 20, 0, 0, 0));
  d.putEvent(makeEvent(a, 6, "sudden-acceleration", 700, 703, 8, 0, 0));
  // Half an hour more in another drive: 14 km, none stopped, 1 event.
  const int64_t b = newDrive(d);
  d.setTotals(b, {1800, 14000, 0});
  d.putEvent(makeEvent(b, 1, "overtake", 10, 15, 25, 0, 0));

  const Summary s = d.summary(a);
  EXPECT_EQ(s.drives, 1);
  EXPECT_DOUBLE_EQ(s.duration, 3600);
  EXPECT_DOUBLE_EQ(s.distance, 36000);
  EXPECT_DOUBLE_EQ(s.stopped, 600);
  EXPECT_DOUBLE_EQ(s.driving(), 3000);
  EXPECT_EQ(s.events, 6);
  EXPECT_DOUBLE_EQ(s.perHour(), 6.0);
  EXPECT_NEAR(s.per100km(), 6 / 0.36, 1e-9);  // 16.67
  EXPECT_EQ(s.by_type.at("overtake"), 3);
  EXPECT_EQ(s.by_type.at("long-stopping"), 2);
  EXPECT_EQ(s.by_type.at("sudden-acceleration"), 1);

  const Summary all = d.summary();
  EXPECT_EQ(all.drives, 2);
  EXPECT_DOUBLE_EQ(all.duration, 5400);
  EXPECT_DOUBLE_EQ(all.distance, 50000);
  EXPECT_DOUBLE_EQ(all.driving(), 4800);
  EXPECT_EQ(all.events, 7);
  EXPECT_NEAR(all.perHour(), 7 / 1.5, 1e-9);
  EXPECT_NEAR(all.per100km(), 7 / 0.5, 1e-9);
  EXPECT_EQ(all.by_type.at("overtake"), 4);

  Diary empty(freshPath("empty.db"));
  EXPECT_EQ(empty.summary().events, 0);
  EXPECT_EQ(empty.summary().perHour(), 0);  // no division by zero
}

TEST(Diary, HostileStringsAreStoredVerbatim) {
  const std::string path = freshPath("diary.db");
  Diary d(path);
  const std::string injection = "overtake'); DROP TABLE events; --";
  const std::string script = "<script>alert(\"taught\")</script>";
  const std::string uri = "file:///x/'; DELETE FROM drives; --.mp4";
  const int64_t drive = newDrive(d, uri);
  d.putEvent(makeEvent(drive, 1, injection, 1, 2, 5, 0, 0));
  d.putEvent(makeEvent(drive, 2, script, 3, 4, 5, 0, 0));
  d.addClip(drive, 2, {"clips/a \"b\", c.webm", 0, kSecond});

  EventFilter f;
  f.type = injection;
  ASSERT_EQ(d.events(f).size(), 1u);
  EXPECT_EQ(d.events(f)[0].type, injection);
  f.type = script;
  ASSERT_EQ(d.events(f).size(), 1u);
  EXPECT_EQ(d.events(f)[0].type, script);
  EXPECT_EQ(d.drives()[0].info.source_uri, uri);
  EXPECT_EQ(d.events().size(), 2u);
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM drives"), "1");
  EXPECT_EQ(d.check(), "ok");
  // And through the exports, read back.
  const Json j = Json::parse(eventsToJson(d.events()));
  EXPECT_EQ(j.asArray()[0].find("type")->asString(), injection);
  EXPECT_EQ(j.asArray()[1].find("type")->asString(), script);
  const auto rows = parseCsv(eventsToCsv(d.events()));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], injection);
  EXPECT_EQ(rows[2][2], script);
  EXPECT_EQ(rows[2].back(), "clips/a \"b\", c.webm");
}

TEST(Diary, ExportsReadBack) {
  Diary d(freshPath("diary.db"));
  const int64_t drive = newDrive(d);
  for (int i = 0; i < 5; i++) d.addSample(drive, {i * 0.5, i * 0.25, i * 6.0, 0.01 * i, 12.0, i * 6.0, 0.0});
  Event e = makeEvent(drive, 4, "sudden-stop-vehicle", 1.0, 2.5, 6.1, 3.0, 512.0);
  e.cause = "vehicle";
  e.actors = {17, 18};
  e.stop_distance = 14.2;
  e.peak_deceleration = 5.3;
  d.putEvent(e);
  d.addClip(drive, 4, {"clips/4.webm", 0, 7500000000});
  EXPECT_THROW(d.addClip(drive, 99, {"clips/99.webm", 0, 1}), DiaryError);
  const std::vector<Event> events = d.events();

  const Json j = Json::parse(eventsToJson(events));
  ASSERT_TRUE(j.isArray());
  ASSERT_EQ(j.size(), 1u);
  const Json& o = j.asArray()[0];
  EXPECT_EQ(o.find("type")->asString(), "sudden-stop-vehicle");
  EXPECT_EQ(o.find("cause")->asString(), "vehicle");
  EXPECT_DOUBLE_EQ(o.find("start")->asNumber(), 1.0);
  EXPECT_DOUBLE_EQ(o.find("end")->asNumber(), 2.5);
  EXPECT_DOUBLE_EQ(o.find("mean_speed")->asNumber(), 6.1);
  EXPECT_DOUBLE_EQ(o.find("stop_distance")->asNumber(), 14.2);
  EXPECT_EQ(o.find("wall_start")->asString(), isoUtc(kStart + kSecond));
  EXPECT_EQ(o.find("actors")->size(), 2u);
  EXPECT_EQ(o.find("clips")->asArray()[0].find("path")->asString(), "clips/4.webm");
  EXPECT_DOUBLE_EQ(o.find("clips")->asArray()[0].find("stream_end")->asNumber(), 7.5);

  const auto rows = parseCsv(eventsToCsv(events));
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_EQ(rows[0].size(), rows[1].size());
  std::map<std::string, std::string> row;
  for (std::size_t i = 0; i < rows[0].size(); i++) row[rows[0][i]] = rows[1][i];
  EXPECT_EQ(row["type"], "sudden-stop-vehicle");
  EXPECT_DOUBLE_EQ(std::stod(row["mean_speed"]), 6.1);
  EXPECT_DOUBLE_EQ(std::stod(row["peak_deceleration"]), 5.3);
  EXPECT_EQ(row["actors"], "17 18");
  EXPECT_EQ(row["clips"], "clips/4.webm");
  EXPECT_EQ(row["wall_start"], isoUtc(kStart + kSecond));

  const Json g = Json::parse(trajectoryToGeoJson(std::vector<DriveTrajectory>{DriveTrajectory{*d.drive(drive), d.trajectory(drive)}}, events));
  EXPECT_EQ(g.find("type")->asString(), "FeatureCollection");
  EXPECT_EQ(g.find("units")->asString(), "m");
  const Json::Array& features = g.find("features")->asArray();
  ASSERT_EQ(features.size(), 2u);
  const Json& line = *features[0].find("geometry");
  EXPECT_EQ(line.find("type")->asString(), "LineString");
  ASSERT_EQ(line.find("coordinates")->size(), 5u);
  EXPECT_DOUBLE_EQ(line.find("coordinates")->asArray()[4].asArray()[0].asNumber(), 1.0);
  EXPECT_DOUBLE_EQ(line.find("coordinates")->asArray()[4].asArray()[1].asNumber(), 24.0);
  const Json& point = *features[1].find("geometry");
  EXPECT_EQ(point.find("type")->asString(), "Point");
  EXPECT_DOUBLE_EQ(point.find("coordinates")->asArray()[1].asNumber(), 512.0);
  EXPECT_EQ(features[1].find("properties")->find("type")->asString(), "sudden-stop-vehicle");

  EXPECT_EQ(isoUtc(0), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(isoUtc(1500000000LL * kSecond + 250000000), "2017-07-14T02:40:00.250Z");
  EXPECT_EQ(isoUtc(kNoTime), "");
}

TEST(Diary, AFullDiaryFailsWithAValueAndStaysConsistent) {
  const std::string path = freshPath("diary.db");
  // The empty schema alone is 16 pages of 4 KB (version 3): room for a few
  // commits beyond it.
  Diary d(path, Diary::Mode::ReadWrite, 128 * 1024);
  const int64_t drive = newDrive(d);
  bool full = false;
  for (int n = 0; n < 200 && !full; n++) {
    for (int i = 0; i < 200; i++) d.addSample(drive, {n * 100.0 + i * 0.5, 0.0, i * 5.0, 0.0, 10.0, 0.0, 0.0});
    try {
      d.commit();
    } catch (const DiaryError& e) {
      EXPECT_EQ(e.kind(), DiaryError::Kind::Full) << e.what();
      full = true;
    }
  }
  ASSERT_TRUE(full);
  EXPECT_GT(d.pendingSamples(), 0u);  // kept for a later try
  EXPECT_LE(d.pendingSamples(), Diary::kMaxPendingSamples);
  EXPECT_EQ(d.check(), "ok");
  EXPECT_LE(fs::file_size(path), 128u * 1024u);
}

TEST(Diary, AnHourAtMotorwaySpeedStaysUnderTwoMegabytes) {
  // The sink's default sampling: every 0.5 s or 5 m, whichever first; at
  // 30 m/s that is every 5 m, 6 samples a second.
  const std::string path = freshPath("diary.db");
  {
    Diary d(path);
    const int64_t drive = newDrive(d);
    double odometer = 0;
    const double dt = 5.0 / 30.0;
    for (int i = 0; i * dt < 3600; i++) {
      const double t = i * dt;
      odometer += 5;
      d.addSample(drive, {t, 3.5 * std::sin(t / 60), odometer, 0.01 * std::sin(t / 30), 30.0 + std::sin(t), odometer, 0});
      if (i % 12 == 0) d.commit();  // every 2 s, as the sink does
    }
    d.putEvent(makeEvent(drive, 1, "overtake", 10, 20, 30, 0, 300));
  }
  { Diary reopen(path); }  // the last connection's close checkpoints the WAL into the file
  const auto bytes = fs::file_size(path);
  std::printf("one hour at 108 km/h, 21600 samples: %ju bytes\n", std::uintmax_t(bytes));
  EXPECT_LT(bytes, 2u * 1024 * 1024);
}
