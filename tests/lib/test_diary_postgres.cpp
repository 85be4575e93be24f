// lib/diary on PostgreSQL, against a real server started for the suite
// (tests/support/postgres_server.hpp): the same writes give the same
// answers as the SQLite diary, recorders writing at once each get their own
// drives and keep every row, a server stopped between commits loses
// nothing, and databases that are not a diary of this version are refused.
#include "diary_samples.hpp"
#include "postgres_server.hpp"
#include "ppd/diary/diary.hpp"
#include "serve/api.hpp"
#include "serve/clip_files.hpp"

#include <gtest/gtest.h>

#include <chrono>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace ppd;
using ppd::test::kSecond;
using ppd::test::kStart;
using namespace ppd::diary;
namespace fs = std::filesystem;

namespace {

std::string freshSqlitePath() { return test::freshDiaryPath("diary.db"); }

// With every figure set, some without a short decimal: each double must
// come back bit for bit.
Event makeEvent(int64_t drive, uint64_t id, const std::string& type, double start, double end, double speed,
                double x, double z) {
  Event e = test::makeEvent(drive, id, type, start, end, speed, x, z);
  e.cause = "vehicle";
  e.end_x = x + 0.1;
  e.stop_distance = e.distance / 3;
  e.peak_deceleration = 1.0 / 3;
  return e;
}

// Two drives of a fleet's car and one of a car nobody named, with
// everything a recorder and the viewer write: samples, totals, events (one
// updated), actor tracks, clips, gaps and marks (one replaced, one taken away).
void writeDrives(Diary& d) {
  DriveInfo van;
  van.source_uri = "rtsp://van-7.lan/stream";
  van.start_wall_ns = kStart;
  van.wall_clock = "reference";
  van.camera_json = "{\"width\": 1280, \"height\":720, \"name\":\"Zoë's \\\"cam\\\"\"}";
  van.vehicle = "van-7";
  van.driver = "Zoë O'Neill";
  const int64_t a = d.beginDrive(van);
  DriveInfo anonymous;
  anonymous.source_uri = "file:///drive.mp4";
  const int64_t b = d.beginDrive(anonymous);
  van.start_wall_ns = kStart + 3600 * kSecond;
  const int64_t c = d.beginDrive(van);
  for (int i = 0; i < 300; i++) {
    const double t = i * 0.2;
    d.addSample(a, {t, 0.01 * i, 1.7 * i, 0.001 * i, 8.5, 1.7 * i, i > 200 ? (i - 200) * 0.2 : 0.0});
    if (i % 3 == 0) d.addSample(c, {t, -0.5 * i, 2.0 * i, -0.002 * i, 10.0, 2.0 * i, 0.0});
    if (i % 50 == 49) d.commit();
  }
  d.addSample(a, {0.2, 9.0, 9.0, 0.0, 0.0, 0.34, 0.0});  // a sample again at the same time: the later one is kept
  d.setTotals(a, {60.0, 508.3, 19.8});
  d.setTotals(c, {59.8, 198.0, 0.0});
  d.commit();

  Track car;
  car.track_id = 17;
  car.object_class = "vehicle";
  car.vehicle_type = "car";
  car.first_seen_ns = 9 * kSecond;
  car.last_seen_ns = 14 * kSecond;
  for (int i = 0; i < 40; i++) car.samples.push_back({9 + i * 0.125, 3.5 - i * 0.01, 20.0 + i * 1.3});
  Track walker;
  walker.track_id = 4;
  walker.object_class = "pedestrian";
  walker.vehicle_type = "none";
  walker.samples.push_back({30.0, -2.0, 55.5});

  Event stop = makeEvent(a, 1, "sudden-stop-vehicle", 10, 13, 6.1, 3.0, 17.0);
  stop.actors = {17};
  stop.complete = false;
  d.putEvent(stop, {car});
  stop.complete = true;
  stop.end_running_ns = 14 * kSecond;
  car.last_seen_ns = 15 * kSecond;
  d.putEvent(stop, {car});  // updated: one row, two writes
  Event crossing = makeEvent(a, 2, "pedestrian-crossing", 30, 32, 2.0, -1.0, 51.0);
  crossing.actors = {4, 17};
  d.putEvent(crossing, {walker});
  d.putEvent(makeEvent(a, 3, "overtake", 40, 45, 14.0, 0.5, 68.0));
  d.putEvent(makeEvent(c, 1, "overtake", 5, 9, 16.0, -2.5, 10.0));
  d.putEvent(makeEvent(c, 2, "long-stopping", 50, 58, 0.2, -25.0, 100.0));
  Event unknown = makeEvent(b, 1, "lane-change", 0, 1, 3.0, 0, 0);
  unknown.start_running_ns = kNoTime;  // sorts first, as SQLite sorts NULL
  d.putEvent(unknown);

  d.addClip(a, 1, {"clips/van-7-1.webm", 5 * kSecond, 19 * kSecond});
  d.addClip(a, 1, {"clips/van-7-1b.webm", 6 * kSecond, 20 * kSecond});
  d.addClip(a, 1, {"clips/van-7-1.webm", 5 * kSecond, 21 * kSecond});  // the same clip rewritten longer
  d.addClip(c, 2, {"clips/van-7-c2.webm", kNoTime, kNoTime});

  Gap lost;
  lost.drive_id = a;
  lost.start_running_ns = 20 * kSecond;
  lost.end_running_ns = 23500 * 1000000LL;
  lost.reason = "camera lost";
  d.addGap(lost);
  lost.drive_id = b;  // a drive without a wall clock: no wall times
  d.addGap(lost);

  Mark m;
  m.drive_id = a;
  m.event_id = 1;
  m.kind = "reviewed";
  m.marked_wall_ns = kStart + 7200 * kSecond;
  d.putMark(m);
  m.event_id = 2;
  m.kind = "reviewed";
  d.putMark(m);
  m.event_id = 1;
  m.kind = "false-alarm";  // replaces the first mark
  d.putMark(m);
  Mark stretch;
  stretch.drive_id = c;
  stretch.kind = "event";
  stretch.event = "near-miss";
  stretch.start_running_ns = 31 * kSecond;
  stretch.end_running_ns = 33 * kSecond;
  stretch.marked_wall_ns = kStart + 7300 * kSecond;
  d.putMark(stretch);
  d.removeMark(a, 2);
  stretch.event = "pothole";
  d.removeMark(d.putMark(stretch));
  m.drive_id = c;
  m.event_id = 1;
  m.kind = "reviewed";
  d.putMark(m);
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string opt(const std::optional<std::string>& v) { return v ? "'" + *v + "'" : "none"; }

std::string dump(const std::vector<Drive>& drives) {
  std::ostringstream o;
  for (const Drive& d : drives)
    o << d.id << " " << d.info.source_uri << " " << d.info.start_wall_ns << " " << d.info.wall_clock << " "
      << d.info.camera_json << " " << opt(d.info.vehicle) << " " << opt(d.info.driver) << " " << num(d.totals.duration)
      << " " << num(d.totals.distance) << " " << num(d.totals.stopped) << "\n";
  return o.str();
}

// `updates` counts an event's writes into that diary: an import writes once.
std::string dump(const std::vector<Event>& events, bool with_updates = true) {
  std::ostringstream o;
  for (const Event& e : events) {
    o << e.drive_id << "/" << e.event_id << " " << e.type << " " << e.complete << " " << (with_updates ? e.updates : 0)
      << " "
      << e.start_running_ns << " " << e.end_running_ns << " " << e.start_stream_ns << " " << e.end_stream_ns << " "
      << e.start_wall_ns << " " << e.end_wall_ns << " " << num(e.confidence) << " " << e.cause << " "
      << num(e.mean_speed) << " " << num(e.distance) << " " << num(e.start_x) << " " << num(e.start_z) << " "
      << num(e.end_x) << " " << num(e.end_z) << " " << num(e.stop_distance) << " " << num(e.peak_deceleration)
      << " actors";
    for (uint64_t a : e.actors) o << " " << a;
    for (const Clip& c : e.clips) o << " clip " << c.path << " " << c.start_stream_ns << " " << c.end_stream_ns;
    o << "\n";
  }
  return o.str();
}

std::string dump(const std::vector<TrajectorySample>& samples) {
  std::ostringstream o;
  for (const TrajectorySample& s : samples)
    o << num(s.t) << " " << num(s.x) << " " << num(s.z) << " " << num(s.yaw) << " " << num(s.speed) << " "
      << num(s.odometer) << " " << num(s.stopped) << "\n";
  return o.str();
}

std::string dump(const std::vector<Track>& tracks) {
  std::ostringstream o;
  for (const Track& t : tracks) {
    o << t.track_id << " " << t.object_class << " " << t.vehicle_type << " " << t.first_seen_ns << " "
      << t.last_seen_ns << ":";
    for (const TrackSample& s : t.samples) o << " " << num(s.t) << "," << num(s.world_x) << "," << num(s.world_z);
    o << "\n";
  }
  return o.str();
}

std::string dump(const std::vector<Gap>& gaps) {
  std::ostringstream o;
  for (const Gap& g : gaps)
    o << g.drive_id << " " << g.start_running_ns << " " << g.end_running_ns << " " << g.start_wall_ns << " "
      << g.end_wall_ns << " " << g.reason << "\n";
  return o.str();
}

// Without the marks' ids: a backend's own (PostgreSQL's sequence moves on
// when a mark is replaced, SQLite's rowid does not).
std::string dump(const std::vector<Mark>& marks) {
  std::ostringstream o;
  for (const Mark& m : marks)
    o << m.drive_id << " " << (m.event_id ? std::to_string(*m.event_id) : "-") << " " << m.kind << " "
      << m.event << " " << m.start_running_ns << " " << m.end_running_ns << " " << m.marked_wall_ns << "\n";
  return o.str();
}

std::string dump(const Summary& s) {
  std::ostringstream o;
  o << s.drives << " " << num(s.duration) << " " << num(s.distance) << " " << num(s.stopped) << " " << s.events << " "
    << s.gaps << " " << num(s.gap_time);
  for (const auto& [type, n] : s.by_type) o << " " << type << "=" << n;
  return o.str();
}

// Every answer a reader (ppd-diary, the viewer) gets, by name.
std::map<std::string, std::string> answers(const Diary& d, bool with_updates = true) {
  std::map<std::string, std::string> out;
  out["drives"] = dump(d.drives());
  out["schema"] = std::to_string(d.schemaVersion());
  out["check"] = d.check();
  std::map<std::string, EventFilter> filters;
  filters["all"] = {};
  filters["type"].type = "overtake";
  filters["from"].from_wall_ns = kStart + 31 * kSecond;
  filters["to"].to_wall_ns = kStart + 31 * kSecond;
  filters["speed"].min_speed = 6.1;
  filters["drive"].drive_id = 1;
  filters["vehicle"].vehicle = "van-7";
  filters["no such vehicle"].vehicle = "bus-1";
  filters["near-start"].near = Place{3.0, 17.5, 1.0};
  filters["near-path"].near = Place{0.6, 102.0, 0.5};  // a trajectory sample during event 1, not its ends
  filters["nowhere"].near = Place{1000, 1000, 1};
  filters["everything"] = {std::string("overtake"), kStart, kStart + 7200 * kSecond, 10.0, Place{-2.5, 10, 5}, 3};
  for (const auto& [name, f] : filters) out["events " + name] = dump(d.events(f), with_updates);
  out["export json"] = eventsToJson(d.events());
  out["export csv"] = eventsToCsv(d.events());
  std::vector<DriveTrajectory> all;
  for (const Drive& drive : d.drives()) {
    const std::string n = std::to_string(drive.id);
    out["trajectory " + n] = dump(d.trajectory(drive.id));
    out["tracks " + n] = dump(d.tracks(drive.id));
    out["gaps " + n] = dump(d.gaps(drive.id));
    out["marks " + n] = dump(d.marks(drive.id));
    out["summary " + n] = dump(d.summary(drive.id));
    out["odometer " + n] = num(d.odometerAt(drive.id, 0.1)) + " " + num(d.odometerAt(drive.id, 33.33)) + " " +
                           num(d.odometerAt(drive.id, -5)) + " " + num(d.odometerAt(drive.id, 1e6));
    all.push_back({drive, d.trajectory(drive.id)});
  }
  out["export geojson"] = trajectoryToGeoJson(all, d.events());
  out["gaps"] = dump(d.gaps());
  out["marks"] = dump(d.marks());
  out["summary"] = dump(d.summary());
  out["no drive"] = d.drive(99) ? "there" : "none";
  return out;
}

// Samples `from` to `to` (exclusive) of a drive at 10 m/s, one every 0.5 s, buffered.
void addSamples(Diary& d, int64_t drive, int from, int to) {
  for (int i = from; i < to; i++) d.addSample(drive, {i * 0.5, 0, i * 5.0, 0, 10, i * 5.0, 0});
}

// A new drive with its first 10 samples committed.
int64_t committedDrive(Diary& d) {
  DriveInfo info;
  info.start_wall_ns = kStart;
  const int64_t drive = d.beginDrive(info);
  addSamples(d, drive, 0, 10);
  d.commit();
  return drive;
}

class PostgresDiary : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!test::whyNoPostgres().empty()) return;
    server_ = std::make_unique<test::PostgresServer>();
  }
  static void TearDownTestSuite() { server_.reset(); }
  void SetUp() override {
    const std::string why = test::whyNoPostgres();
    if (!why.empty()) GTEST_SKIP() << "no PostgreSQL server to test against: " << why;
    ASSERT_TRUE(server_->started()) << server_->log();
  }
  // The same drives written into a fresh PostgreSQL database and a fresh
  // SQLite file: their locations.
  static std::pair<std::string, std::string> sameDrivesInBoth(const std::string& database) {
    const std::string uri = server_->freshDatabase(database), path = freshSqlitePath();
    Diary pg(uri);
    Diary sqlite(path);
    writeDrives(pg);
    writeDrives(sqlite);
    return {uri, path};
  }
  static std::unique_ptr<test::PostgresServer> server_;
};
std::unique_ptr<test::PostgresServer> PostgresDiary::server_;

}  // namespace

TEST_F(PostgresDiary, TheSameWritesGiveTheSameAnswersAsSqlite) {
  const auto [uri, path] = sameDrivesInBoth("same_answers");
  const Diary pg(uri, Diary::Mode::ReadOnly);
  const Diary sqlite(path, Diary::Mode::ReadOnly);
  const auto want = answers(sqlite), got = answers(pg);
  for (const auto& [name, text] : want) EXPECT_EQ(got.at(name), text) << name;
  // What the comparison covers is not empty or trivially alike.
  EXPECT_EQ(pg.drives().size(), 3u);
  EXPECT_EQ(pg.drives()[0].info.vehicle, std::optional<std::string>("van-7"));
  EXPECT_EQ(pg.events().size(), 6u);
  EXPECT_EQ(pg.events()[0].updates, 2);
  EXPECT_EQ(pg.events()[0].clips.size(), 2u);
  EXPECT_EQ(pg.marks().size(), 3u);
  EXPECT_EQ(pg.trajectory(1).size(), 300u);
  EXPECT_NE(want.at("events near-path"), "");
  EXPECT_EQ(pg.schemaVersion(), Diary::kSchemaVersion);
  // Read-only means it.
  try {
    Diary reader(uri, Diary::Mode::ReadOnly);
    reader.beginDrive({});
    ADD_FAILURE() << "a read-only diary took a drive";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::ReadOnly) << e.what();
  }
}

// Recorders of a fleet writing into one database from the start: each
// drive its own id from the sequence, every row of every drive there.
TEST_F(PostgresDiary, WritersAtOnceGetDistinctDrivesAndKeepEveryRow) {
  const std::string uri = server_->freshDatabase("many_writers");
  constexpr int kWriters = 4, kDrives = 3, kEvents = 15;
  std::vector<std::vector<int64_t>> ids(kWriters);
  std::vector<std::string> errors(kWriters);
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; w++)
    threads.emplace_back([&, w] {
      try {
        Diary d(uri);  // the first to come creates the schema while the others wait for it
        DriveInfo info;
        info.vehicle = "car-" + std::to_string(w);
        info.start_wall_ns = kStart;
        for (int n = 0; n < kDrives; n++) ids[w].push_back(d.beginDrive(info));
        for (int i = 0; i < kEvents; i++)
          for (int n = 0; n < kDrives; n++) {
            for (int s = 0; s < 10; s++) d.addSample(ids[w][n], {i * 1.0 + s * 0.1, 0, double(i), 0, 10, 0, 0});
            d.putEvent(makeEvent(ids[w][n], uint64_t(i + 1), "overtake", i, i + 0.5, 10, 0, i));
          }
      } catch (const std::exception& e) {
        errors[w] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_EQ(e, "");
  const Diary d(uri, Diary::Mode::ReadOnly);
  const std::vector<Drive> drives = d.drives();
  ASSERT_EQ(drives.size(), std::size_t(kWriters * kDrives));
  std::set<int64_t> distinct;
  for (const auto& mine : ids) distinct.insert(mine.begin(), mine.end());
  EXPECT_EQ(distinct.size(), std::size_t(kWriters * kDrives));
  for (int w = 0; w < kWriters; w++)
    for (int64_t id : ids[w]) {
      EXPECT_EQ(d.drive(id)->info.vehicle, std::optional<std::string>("car-" + std::to_string(w)));
      EXPECT_EQ(d.events(EventFilter{std::nullopt, {}, {}, {}, {}, id}).size(), std::size_t(kEvents)) << id;
      EXPECT_EQ(d.trajectory(id).size(), std::size_t(kEvents * 10)) << id;
    }
  EXPECT_EQ(d.summary().events, kWriters * kDrives * kEvents);
}

// The database's server goes away between two commits and comes back: the
// commits while it is away fail (Io) and keep their buffer, the next one
// after reconnects, and nothing written before, during or after is lost.
TEST_F(PostgresDiary, AServerStoppedBetweenCommitsLosesNothing) {
  const std::string uri = server_->freshDatabase("outage");
  Diary d(uri);
  const int64_t drive = committedDrive(d);
  d.putEvent(makeEvent(drive, 1, "overtake", 1, 3, 10, 0, 10));

  server_->stop();
  addSamples(d, drive, 10, 20);
  try {
    d.commit();
    ADD_FAILURE() << "a commit succeeded with the server down";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::Io) << e.what();
    EXPECT_NE(std::string(e.what()).find("127.0.0.1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(d.pendingSamples(), 10u);
  const Event late = makeEvent(drive, 2, "long-stopping", 6, 9, 0.5, 0, 40);
  try {
    d.putEvent(late);
    ADD_FAILURE() << "an event was stored with the server down";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::Io) << e.what();  // not Other: the sink keeps it to retry
  }
  addSamples(d, drive, 20, 25);
  EXPECT_THROW(d.commit(), DiaryError);
  EXPECT_EQ(d.pendingSamples(), 15u);

  ASSERT_TRUE(server_->start()) << server_->log();
  d.commit();
  EXPECT_EQ(d.pendingSamples(), 0u);
  d.putEvent(late);  // what the sink retries
  const std::vector<TrajectorySample> samples = d.trajectory(drive);
  ASSERT_EQ(samples.size(), 25u);
  for (int i = 0; i < 25; i++) EXPECT_DOUBLE_EQ(samples[std::size_t(i)].t, i * 0.5);
  ASSERT_EQ(d.events().size(), 2u);
  EXPECT_EQ(d.events()[1].type, "long-stopping");
  EXPECT_EQ(d.droppedSamples(), 0u);
  // A reader opened before the outage reads again after it.
  EXPECT_EQ(d.summary().events, 2);
}

// A server that stops answering without closing the connection (its
// processes frozen, its kernel still acknowledging): a write fails as Io
// once the answer is 10 s late instead of waiting for ever, and the first
// write after the server answers again reconnects and goes in.
TEST_F(PostgresDiary, AServerThatStopsAnsweringFailsAWriteIn10sAndLosesNothing) {
  const std::string uri = server_->freshDatabase("frozen");
  Diary d(uri);
  const int64_t drive = committedDrive(d);
  server_->freeze();
  addSamples(d, drive, 10, 20);
  const auto before = std::chrono::steady_clock::now();
  try {
    d.commit();
    ADD_FAILURE() << "a commit succeeded with the server frozen";
  } catch (const DiaryError& e) {
    EXPECT_EQ(e.kind(), DiaryError::Kind::Io) << e.what();
    EXPECT_NE(std::string(e.what()).find("did not answer"), std::string::npos) << e.what();
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
  server_->thaw();
  std::printf("a commit to a frozen server failed after %.2f s\n", waited);
  EXPECT_GE(waited, 9.5);
  EXPECT_LT(waited, 15.0);
  EXPECT_EQ(d.pendingSamples(), 10u);
  d.commit();
  d.putEvent(makeEvent(drive, 1, "overtake", 1, 3, 10, 0, 10));
  ASSERT_EQ(d.trajectory(drive).size(), 20u);
  EXPECT_EQ(d.events().size(), 1u);
}

// A database that is not a diary of this program's version is left alone;
// a server that is not there is Io (the sink tries again), with the
// location's password never in a message.
TEST_F(PostgresDiary, RefusesWhatIsNotItsDiaryAndNamesNoPassword) {
  auto kindOf = [](const std::string& uri, Diary::Mode mode) {
    try {
      Diary d(uri, mode);
    } catch (const DiaryError& e) {
      EXPECT_EQ(std::string(e.what()).find("s3cret"), std::string::npos) << e.what();
      return e.kind();
    }
    return DiaryError::Kind::Other;
  };
  const std::string newer = server_->freshDatabase("newer");
  { Diary d(newer); }
  ASSERT_EQ(server_->exec("newer", "UPDATE ppd_schema SET version = " + std::to_string(Diary::kSchemaVersion + 1)), "");
  EXPECT_EQ(kindOf(newer, Diary::Mode::ReadWrite), DiaryError::Kind::NewerSchema);
  EXPECT_EQ(kindOf(newer, Diary::Mode::ReadOnly), DiaryError::Kind::NewerSchema);
  const std::string foreign = server_->freshDatabase("foreign_drives");
  ASSERT_EQ(server_->exec("foreign_drives", "CREATE TABLE drives (plate text)"), "");
  EXPECT_EQ(kindOf(foreign, Diary::Mode::ReadWrite), DiaryError::Kind::Corrupt);
  EXPECT_EQ(server_->exec("foreign_drives", "SELECT plate FROM drives"), "");  // untouched
  EXPECT_NE(server_->exec("foreign_drives", "SELECT 1 FROM ppd_schema"), "");
  const std::string empty = server_->freshDatabase("empty");
  EXPECT_EQ(kindOf(empty, Diary::Mode::ReadOnly), DiaryError::Kind::Corrupt);
  EXPECT_EQ(kindOf("postgresql://ppd:s3cret@127.0.0.1:" + std::to_string(server_->port()) + "/missing",
                   Diary::Mode::ReadWrite),
            DiaryError::Kind::CannotOpen);
  EXPECT_EQ(kindOf("postgres://ppd:s3cret@127.0.0.1:" + std::to_string(test::freePort()) + "/diary",
                   Diary::Mode::ReadWrite),
            DiaryError::Kind::Io);
  // With a password the server does not ask for (trust), a diary all the same.
  Diary with_password("postgresql://ppd:s3cret@127.0.0.1:" + std::to_string(server_->port()) + "/empty");
  EXPECT_EQ(with_password.path().find("s3cret") != std::string::npos, true);  // path() opens it again
  EXPECT_EQ(with_password.schemaVersion(), Diary::kSchemaVersion);
}

// A car back at the depot: its SQLite diary imported into the fleet's.
// Everything a reader sees is the car's; a second import, and one that
// completes an import cut short, change nothing.
// What `ppd-diary` prints for `args` (the diary's location after the command's name).
std::string ppdDiary(const std::string& tool, const std::vector<std::string>& args, const std::string& location) {
  std::string cmd = "'" + tool + "' " + args[0] + " '" + location + "'";
  for (std::size_t i = 1; i < args.size(); i++) cmd += " '" + args[i] + "'";
  cmd += " 2>&1";
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    out += "exit " + std::to_string(pclose(p));
  }
  return out;
}

// The readers themselves, not only the library under them: `ppd-diary
// list/search/summary/export` and the viewer's API give the same text on a
// PostgreSQL diary as on the SQLite diary of the same drives.
TEST_F(PostgresDiary, PpdDiaryAndTheViewerAnswerAsOnSqlite) {
  const char* tool = std::getenv("PPD_DIARY");
  if (!tool || !fs::exists(tool)) GTEST_SKIP() << "PPD_DIARY names no ppd-diary to run (meson test sets it)";
  const auto [uri, path] = sameDrivesInBoth("reader_answers");
  const std::vector<std::vector<std::string>> commands = {
      {"list"}, {"list", "--drive", "2"}, {"search"}, {"search", "--type", "overtake"},
      {"search", "--vehicle", "van-7"}, {"search", "--min-speed", "20"}, {"search", "--near", "3,17.5", "--radius", "1"},
      {"summary"}, {"summary", "--drive", "1"}, {"export", "--format", "json"}, {"export", "--format", "csv"},
      {"export", "--format", "geojson"}};
  for (const auto& c : commands) {
    std::string name;
    for (const auto& a : c) name += a + " ";
    const std::string want = ppdDiary(tool, c, path), got = ppdDiary(tool, c, uri);
    EXPECT_EQ(got, want) << name;
    EXPECT_NE(want.rfind("exit 0"), std::string::npos) << name << want;
    EXPECT_GT(want.size(), 40u) << name << want;  // an answer, not an empty table
  }
  const Diary pg(uri, Diary::Mode::ReadOnly);
  const Diary sqlite(path, Diary::Mode::ReadOnly);
  const serve::ClipFolder clips("");
  const serve::DiaryApi pg_api(pg, clips, "/nowhere"), sqlite_api(sqlite, clips, "/nowhere");
  const std::vector<std::pair<std::string, serve::QueryParams>> requests = {
      {"/drives", {}}, {"/events", {}}, {"/events", {{"type", "overtake"}}}, {"/events", {{"vehicle", "van-7"}}},
      {"/events", {{"q", "over"}}}, {"/summary", {}}, {"/summary", {{"drive", "1"}}}, {"/marks", {}},
      {"/drives/1", {}}, {"/drives/1/trajectory", {}}, {"/drives/2/trajectory", {}}, {"/drives/1/events/1", {}}};
  // A mark's own id is its backend's: PostgreSQL's sequence never gives a
  // removed or replaced mark's id again, SQLite does. The viewer only hands
  // it back to remove the mark.
  const auto withoutMarkIds = [](std::string text) {
    const std::string key = "{\"id\":";
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
      const std::size_t comma = text.find(',', at);
      if (comma == std::string::npos) break;
      text.erase(at + 1, comma - at);
    }
    return text;
  };
  for (const auto& [route, query] : requests) {
    std::string want = sqlite_api.get(route, query), got = pg_api.get(route, query);
    if (route == "/marks") {
      want = withoutMarkIds(want);
      got = withoutMarkIds(got);
    }
    EXPECT_EQ(got, want) << route;
    EXPECT_GT(want.size(), 10u) << route << want;
  }
}

TEST_F(PostgresDiary, ImportingACarsDiaryTwiceGivesTheRowsOfOnce) {
  const std::string path = freshSqlitePath();
  {
    Diary car(path);
    writeDrives(car);
  }
  const Diary car(path, Diary::Mode::ReadOnly);
  const std::string uri = server_->freshDatabase("imported");
  ImportResult first;
  {
    Diary fleet(uri);
    first = importDrives(car, fleet);
  }
  EXPECT_EQ(first.drives_added, 3);
  EXPECT_EQ(first.events_added, 6);
  const auto want = answers(car, false);
  std::map<std::string, std::string> once;
  {
    const Diary fleet(uri, Diary::Mode::ReadOnly);
    for (const auto& [name, text] : want) EXPECT_EQ(answers(fleet, false).at(name), text) << name;
    once = answers(fleet, true);  // with the updates: written once each
  }
  {
    Diary fleet(uri);
    const ImportResult again = importDrives(car, fleet);
    EXPECT_EQ(again.drives_added, 0);
    EXPECT_EQ(again.drives_found, 3);
    EXPECT_EQ(again.events_added, 0);
  }
  {
    const Diary fleet(uri, Diary::Mode::ReadOnly);
    EXPECT_EQ(answers(fleet, true), once);
  }
  // An import stopped half way (rows of the first drive and the second's gap missing).
  ASSERT_EQ(server_->exec("imported", "DELETE FROM events WHERE drive_id = 1 AND event_id = 3; "
                                      "DELETE FROM trajectory WHERE drive_id = 1 AND t_ms > 30000; "
                                      "DELETE FROM gaps WHERE drive_id = 2"),
            "");
  {
    Diary fleet(uri);
    const ImportResult rest = importDrives(car, fleet);
    EXPECT_EQ(rest.drives_added, 0);
    EXPECT_EQ(rest.events_added, 1);
  }
  const Diary fleet(uri, Diary::Mode::ReadOnly);
  EXPECT_EQ(answers(fleet, true), once);
}
