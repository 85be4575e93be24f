// lib/diary's DriveRecorder without a pipeline: the calls ppddiarysink makes
// for a drive's frames, and what the diary holds after them. The trajectory
// sampled by time and by distance; totals summed frame by frame, the first
// frame no stop and a gap neither driving nor standing; a track's path
// kept for a minute and given to the events that name it; the wall clock
// from a reference or the system; a diary that fails or stalls keeps what
// it has not taken (events, samples, gaps, clips waiting for their event)
// and gets all of it later; locations that cannot be written or are not
// diaries.
#include "diary_samples.hpp"
#include "gated_diary.hpp"

#include "ppd/diary/recorder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using namespace ppd::diary;
using ppd::test::gated;
using ppd::test::Gate;
using ppd::test::kSecond;
using ppd::test::kStart;
using ppd::test::makeEvent;
using ppd::test::Notices;
using std::chrono::milliseconds;

namespace {

// A recorder writing into a fresh SQLite diary at `path` (through `gate` when given).
std::unique_ptr<DriveRecorder> recorder(const std::string& path, RecorderOptions options = {},
                                        Gate* gate = nullptr, Notices* notices = nullptr,
                                        WriterOptions writer_options = {}) {
  std::unique_ptr<Diary> diary = gate ? gated(path, *gate) : std::make_unique<Diary>(path);
  auto writer = std::make_unique<DiaryWriter>(std::move(diary), path, 0,
                                              notices ? notices->listener() : DiaryWriter::Listener(),
                                              writer_options);
  return std::make_unique<DriveRecorder>(std::move(writer), options);
}

void begin(DriveRecorder& r) {
  DriveInfo info;
  info.source_uri = "file:///drive.mp4";
  r.beginDrive(info, 0, kStart, kNoTime);
}

Pose pose(double x, double z, double speed, bool valid = true) {
  Pose p;
  p.x = x;
  p.z = z;
  p.speed = speed;
  p.valid = valid;
  return p;
}

// The recorder's end of a drive, then the diary read back.
void finish(DriveRecorder& r) {
  r.endDrive();
  ASSERT_TRUE(r.writer()->drain(milliseconds(20000)));
  r.writer()->finish(milliseconds(1000));
}

TrackObservation track(uint64_t id, double t, double x, double z) {
  TrackObservation o;
  o.id = id;
  o.object_class = "vehicle";
  o.vehicle_type = "bus";
  o.first_seen_ns = int64_t(t * kSecond);
  o.last_seen_ns = int64_t(t * kSecond);
  o.world_x = x;
  o.world_z = z;
  return o;
}

}  // namespace

TEST(DriveRecorder, SamplesTheTrajectoryByTimeAndByDistanceAndSumsEveryFrame) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  RecorderOptions options;
  options.sample_interval = 1.0;
  options.sample_distance = 5.0;
  auto r = recorder(path, options);
  begin(*r);
  // 10 fps: 10 s at 2 m/s (a sample each second: 2 m apart), 10 s at
  // 20 m/s (5 m every 0.25 s: by distance), 5 s standing (each second).
  // The first frame has no measurement: its interval is not a stop.
  double z = 0;
  for (int i = 0; i <= 250; i++) {
    const double t = i / 10.0;
    const double speed = i == 0 ? 0 : t <= 10 ? 2 : t <= 20 ? 20 : 0;
    if (i > 0) z += (t <= 10 ? 2 : t <= 20 ? 20 : 0) * 0.1;
    r->onPose(t, pose(0, z, speed, i > 0));
    r->onTracks(t, {});
    r->endFrame(t);
  }
  EXPECT_NEAR(r->totals().duration, 25.0, 1e-9);
  EXPECT_NEAR(r->totals().distance, 220.0, 1e-9);
  // From the frame at 20.1 s on (the one at 20 s drove its interval).
  EXPECT_NEAR(r->totals().stopped, 4.9, 1e-9);
  finish(*r);

  Diary d(path, Diary::Mode::ReadOnly);
  const Drive drive = d.drives().at(0);
  EXPECT_NEAR(drive.totals.distance, 220.0, 1e-9) << "the totals as of the last frame";
  EXPECT_NEAR(drive.totals.duration, 25.0, 1e-9);
  const std::vector<TrajectorySample> traj = d.trajectory(drive.id);
  // 0..10 s: 11 samples a second apart; 10..20 s: every 5 m (the sample
  // at 10 s starts it): at 10.3, 10.6, ... (0.3 s for 6 m, the first frame
  // at or past 5 m); 20..25 s: every second.
  ASSERT_GE(traj.size(), 11u + 30u);
  for (int i = 0; i <= 10; i++) EXPECT_NEAR(traj[i].t, i, 1e-9);
  for (std::size_t i = 1; i < traj.size(); i++) {
    const double dt = traj[i].t - traj[i - 1].t, dd = traj[i].odometer - traj[i - 1].odometer;
    EXPECT_TRUE(dt >= 1.0 - 1e-9 || dd >= 5.0 - 1e-9) << "sample " << i << " due neither by time nor distance";
    EXPECT_TRUE(dt <= 1.0 + 1e-9 && (dd <= 5.0 + 2.0 + 1e-9)) << "sample " << i << " late";
  }
  EXPECT_NEAR(traj.back().stopped, traj.back().t - 20.1, 1e-3) << "stopped since 20.1 s";
}

TEST(DriveRecorder, AGapIsNeitherDrivingNorStandingAndIsStoredWithItsTimes) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  auto r = recorder(path);
  begin(*r);
  for (int i = 0; i <= 50; i++) r->onPose(i / 10.0, pose(0, i, 10));
  Gap gap;
  gap.start_running_ns = 5 * kSecond;
  gap.end_running_ns = 65 * kSecond;
  gap.reason = "camera lost";
  EXPECT_TRUE(r->onGap(gap));
  // The camera comes back a minute later and 600 m on: neither counts.
  for (int i = 650; i <= 700; i++) r->onPose(i / 10.0, pose(0, 650, 0));
  EXPECT_NEAR(r->totals().duration, 10.0, 1e-9);
  EXPECT_NEAR(r->totals().distance, 50.0, 1e-9);
  EXPECT_NEAR(r->totals().stopped, 5.0, 1e-9);
  Gap bad;
  bad.start_running_ns = 70 * kSecond;
  EXPECT_FALSE(r->onGap(bad)) << "a gap without its end";
  bad.end_running_ns = 69 * kSecond;
  EXPECT_FALSE(r->onGap(bad)) << "a gap ending before it starts";
  finish(*r);

  Diary d(path, Diary::Mode::ReadOnly);
  const std::vector<Gap> gaps = d.gaps();
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].reason, "camera lost");
  EXPECT_EQ(gaps[0].start_wall_ns, kStart + 5 * kSecond);
  EXPECT_DOUBLE_EQ(gaps[0].seconds(), 60.0);
}

TEST(DriveRecorder, KeepsAMinuteOfEachTracksPathForTheEventsThatNameIt) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  auto r = recorder(path);
  begin(*r);
  // Track 7 from 0 s to 100 s, 10 fps; track 8 tentative all along; track
  // 9 seen from 0 to 5 s only.
  for (int i = 0; i <= 1000; i++) {
    const double t = i / 10.0;
    std::vector<TrackObservation> tracks = {track(7, t, -3.5, t)};
    TrackObservation tentative = track(8, t, 0, 0);
    tentative.tentative = true;
    tracks.push_back(tentative);
    if (t <= 5) tracks.push_back(track(9, t, 3.5, t));
    r->onPose(t, pose(0, 10 * t, 10));
    r->onTracks(t, tracks);
    if (i == 40) {
      Event e = makeEvent(0, 1, "overtaken", 1, 4, 10, 0, 10);
      e.actors = {9, 8};
      r->onEvent(e);
    }
    r->endFrame(t);
  }
  EXPECT_EQ(r->trackCount(), 1u) << "track 9 gone for over a minute is forgotten, the tentative never kept";
  Event e = makeEvent(0, 2, "overtake", 95, 99, 10, 0, 950);
  e.actors = {7, 9};
  r->onEvent(e);
  finish(*r);

  Diary d(path, Diary::Mode::ReadOnly);
  const std::vector<Track> tracks = d.tracks(d.drives().at(0).id);
  ASSERT_EQ(tracks.size(), 2u) << "each event's known actors: 9 for the first, 7 for the second";
  const Track& nine = tracks[0].track_id == 9 ? tracks[0] : tracks[1];
  const Track& seven = tracks[0].track_id == 7 ? tracks[0] : tracks[1];
  EXPECT_EQ(nine.track_id, 9u);
  EXPECT_EQ(seven.track_id, 7u);
  EXPECT_EQ(seven.object_class, "vehicle");
  EXPECT_EQ(seven.vehicle_type, "bus");
  EXPECT_EQ(seven.first_seen_ns, 0) << "first seen as first told";
  EXPECT_EQ(seven.last_seen_ns, 100 * kSecond);
  // Every 0.5 s over the last minute (40..100 s), its positions as given.
  ASSERT_EQ(seven.samples.size(), 121u);
  EXPECT_NEAR(seven.samples.front().t, 40.0, 1e-9);
  EXPECT_NEAR(seven.samples.back().t, 100.0, 1e-9);
  for (const TrackSample& s : seven.samples) {
    EXPECT_DOUBLE_EQ(s.world_x, -3.5);
    EXPECT_DOUBLE_EQ(s.world_z, s.t);
  }
  // Track 9 as it was when the first event was stored: 0..4 s.
  ASSERT_EQ(nine.samples.size(), 9u);
  EXPECT_NEAR(nine.samples.back().t, 4.0, 1e-9);
}

TEST(DriveRecorder, TheWallClockIsTheReferenceElseTheSystemsAtRunningTimeZero) {
  for (const bool reference : {true, false}) {
    const std::string path = ppd::test::freshDiaryPath("recorder.db");
    auto r = recorder(path);
    DriveInfo info;
    info.vehicle = "van-7";
    // The first frame at running time 2 s.
    r->beginDrive(info, 2 * kSecond, reference ? kStart + 2 * kSecond : kNoTime, kStart + 5 * kSecond);
    r->beginDrive(info, 0, kStart + 100 * kSecond, kNoTime);  // a second call changes nothing
    r->onPose(2, pose(0, 0, 0, false));
    finish(*r);
    Diary d(path, Diary::Mode::ReadOnly);
    ASSERT_EQ(d.drives().size(), 1u);
    const Drive drive = d.drives()[0];
    EXPECT_EQ(drive.info.wall_clock, reference ? "reference" : "system");
    EXPECT_EQ(drive.info.start_wall_ns, reference ? kStart : kStart + 3 * kSecond);
    EXPECT_EQ(drive.info.vehicle, std::optional<std::string>("van-7"));
  }
}

TEST(DriveRecorder, CommitsTheTrajectoryEveryCommitIntervalWithoutAnEvent) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  RecorderOptions options;
  options.commit_interval = 2.0;
  auto r = recorder(path, options);
  begin(*r);
  for (int i = 0; i <= 100; i++) {
    r->onPose(i / 10.0, pose(0, i, 10));
    r->endFrame(i / 10.0);
  }
  // The drive has not ended: what a reader sees was committed on the way.
  double seen = -1;
  for (int tries = 0; tries < 400 && seen < 10; tries++) {  // up to 20 s
    std::this_thread::sleep_for(milliseconds(50));
    try {
      Diary reader(path, Diary::Mode::ReadOnly);
      const auto traj = reader.trajectory(reader.drives().at(0).id);
      if (!traj.empty()) seen = traj.back().t;
    } catch (const std::exception&) {
      // not written yet
    }
  }
  EXPECT_GE(seen, 10.0) << "the commit at 10 s";
  finish(*r);
}

TEST(DriveRecorder, WhileTheDiaryFailsEventsSamplesGapsAndClipsAreKeptAndWrittenLater) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  Gate gate;
  Notices notices;
  WriterOptions writer_options;
  writer_options.retry_interval = milliseconds(20);
  auto r = recorder(path, {}, &gate, &notices, writer_options);
  begin(*r);
  ASSERT_TRUE(r->writer()->drain(milliseconds(5000)));
  {
    std::lock_guard<std::mutex> lock(gate.m);
    gate.failures = 30;  // a server down for 30 tries
  }
  // A clip told before its event, events growing then complete, a gap.
  EXPECT_TRUE(r->onClip(2, {"clips/2.webm", 10 * kSecond, 30 * kSecond}));
  EXPECT_FALSE(r->onClip(2, {"", 0, 0})) << "a clip without a path";
  for (int i = 0; i <= 400; i++) {
    const double t = i / 10.0;
    r->onPose(t, pose(0, 10 * t, 10));
    if (i % 50 == 25) r->onEvent(makeEvent(0, uint64_t(i / 50 + 1), "overtake", t - 2, t, 10, 0, 10 * t));
    if (i == 300) {
      Gap g;
      g.start_running_ns = 30 * kSecond;
      g.end_running_ns = 31 * kSecond;
      EXPECT_TRUE(r->onGap(g));
    }
    r->endFrame(t);
  }
  finish(*r);
  EXPECT_EQ(notices.count(WriterNotice::What::Failed), 1) << "one notice per run of failures";
  EXPECT_EQ(notices.count(WriterNotice::What::Recovered), 1);
  const WriterCounts c = r->writer()->counts();
  EXPECT_GE(c.events_late, 1u);
  EXPECT_EQ(c.events_waiting + c.events_dropped + c.samples_dropped + c.clips_dropped + c.clips_waiting, 0u);

  Diary d(path, Diary::Mode::ReadOnly);
  const Drive drive = d.drives().at(0);
  EXPECT_EQ(d.events().size(), 8u);
  EXPECT_EQ(d.gaps().size(), 1u);
  EXPECT_NEAR(d.trajectory(drive.id).back().t, 40.0, 1e-9);
  EXPECT_NEAR(drive.totals.duration, 39.9, 1e-9) << "the first frame after the gap starts again";
  const std::vector<Event> events = d.events();
  ASSERT_EQ(events[1].clips.size(), 1u);
  EXPECT_EQ(events[1].clips[0].path, "clips/2.webm");
}

TEST(DriveRecorder, EventsAreKeptWhileTheDiaryStallsAndTheNewestVersionGoesIn) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  Gate gate;
  auto r = recorder(path, {}, &gate);
  begin(*r);
  ASSERT_TRUE(r->writer()->drain(milliseconds(5000)));
  gate.set(false);  // from here the diary does not answer
  const auto before = std::chrono::steady_clock::now();
  for (int i = 0; i <= 300; i++) {
    const double t = i / 10.0;
    r->onPose(t, pose(0, 10 * t, 10));
    if (i % 100 == 50) r->onEvent(makeEvent(0, uint64_t(i / 100 + 1), "overtake", t - 2, t, 10, 0, 10 * t));
    if (i == 60) r->onEvent(makeEvent(0, 1, "overtake", 3, 6, 10, 0, 30));  // event 1 grows while it waits
    r->endFrame(t);
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count(), 1.0)
      << "the recorder waited for the diary";
  EXPECT_FALSE(r->writer()->drain(milliseconds(200)));
  EXPECT_GE(r->writer()->counts().events_waiting, 2u);
  gate.set(true);
  finish(*r);
  Diary d(path, Diary::Mode::ReadOnly);
  const std::vector<Event> events = d.events();
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].end_running_ns, 6 * kSecond) << "the newer version of event 1";
  EXPECT_EQ(d.trajectory(d.drives().at(0).id).size(), 61u);
}

TEST(DriveRecorder, OpensADiaryRefusesAFileThatIsNotOneAndSaysWhyInWords) {
  const std::string path = ppd::test::freshDiaryPath("recorder.db");
  OpenedWriter ok = openWriter(path, 0, nullptr);
  EXPECT_TRUE(ok.writer);
  EXPECT_FALSE(ok.error);
  EXPECT_FALSE(ok.refused);

  // Random bytes: refused, and left as they were.
  const std::string garbage = ppd::test::freshDiaryPath("garbage.db");
  std::string bytes(4096, '\0');
  for (std::size_t i = 0; i < bytes.size(); i++) bytes[i] = char((i * 7919) % 251);
  std::ofstream(garbage, std::ios::binary) << bytes;
  OpenedWriter bad = openWriter(garbage, 0, nullptr);
  EXPECT_TRUE(bad.refused);
  EXPECT_FALSE(bad.writer);
  ASSERT_TRUE(bad.error);
  std::stringstream back;
  back << std::ifstream(garbage, std::ios::binary).rdbuf();
  EXPECT_EQ(back.str(), bytes);

  // A folder that cannot be made: nothing saved, no writer, not refused.
  OpenedWriter lost = openWriter("/proc/ppd-no-such/diary.db", 0, nullptr);
  EXPECT_FALSE(lost.writer);
  EXPECT_FALSE(lost.refused);
  ASSERT_TRUE(lost.error);
  EXPECT_EQ(lost.error->kind(), DiaryError::Kind::CannotOpen);
  DriveRecorder nothing(std::move(lost.writer));
  begin(nothing);
  nothing.onPose(0, pose(0, 0, 0));
  nothing.onEvent(makeEvent(0, 1, "overtake", 0, 1, 10, 0, 0));
  nothing.endDrive();  // without a writer every call is taken and nothing written
  EXPECT_TRUE(nothing.started());

  EXPECT_EQ(failureText(DiaryError::Kind::Full, "d.db", "an event"),
            "No space left on device for the diary \"d.db\": an event is not saved yet (kept and retried "
            "while the drive goes on).");
  EXPECT_EQ(failureText(DiaryError::Kind::Busy, "d.db", "the drive"),
            "The diary \"d.db\" has been locked by another program for more than 5 s: the drive is not saved "
            "yet (kept and retried).");
  EXPECT_EQ(failureText(DiaryError::Kind::ReadOnly, "d.db", "the drive"),
            "Cannot write the diary \"d.db\": the drive is not being saved.");
  EXPECT_EQ(failureText(DiaryError::Kind::Corrupt, "d.db", "the drive"),
            "The diary file \"d.db\" is not usable: the drive is not being saved.");
  EXPECT_EQ(failureText(DiaryError::Kind::Io, "d.db", "a gap"),
            "Writing the diary \"d.db\" failed: a gap is not saved yet (kept and retried).");
}
