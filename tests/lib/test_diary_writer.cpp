// lib/diary's DiaryWriter without a pipeline: over an SQLite diary behind
// a gate that stalls every write (a server that does not answer) or fails
// them (a server that is down), the caller's calls return at once; once
// the gate opens every row is there, in order, the latest version of each
// event; failures are told once per run and what the bounds let go is
// counted and told.
#include "diary_samples.hpp"
#include "gated_diary.hpp"

#include "ppd/diary/writer.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <vector>

using namespace ppd::diary;
using ppd::test::gated;
using ppd::test::Gate;
using ppd::test::makeEvent;
using ppd::test::Notices;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

DriveInfo driveInfo() {
  DriveInfo info;
  info.source_uri = "file:///drive.mp4";
  info.start_wall_ns = ppd::test::kStart;
  info.vehicle = "van-7";
  return info;
}

TrajectorySample sample(double t) {
  TrajectorySample s;
  s.t = t;
  s.z = 10 * t;
  s.speed = 10;
  s.odometer = 10 * t;
  return s;
}

}  // namespace

TEST(DiaryWriter, ADiaryThatStallsNeverHoldsTheCallerAndGetsEveryRowInOrderWhenItAnswers) {
  const std::string path = ppd::test::freshDiaryPath("writer.db");
  Gate gate;
  gate.set(false);  // from the first write on, the diary does not answer
  DiaryWriter writer(gated(path, gate), path, 0, nullptr);
  const Clock::time_point before = Clock::now();
  writer.beginDrive(driveInfo());
  double slowest_ms = 0;
  for (int i = 0; i < 200; i++) {
    const Clock::time_point call = Clock::now();
    writer.addSample(sample(i * 0.5));
    if (i % 20 == 10) writer.putEvent(makeEvent(0, uint64_t(i / 20 + 1), "overtake", i * 0.5, i * 0.5 + 2, 10, 0, 5 * i));
    if (i % 4 == 0) writer.commit();
    slowest_ms = std::max(slowest_ms, std::chrono::duration<double, std::milli>(Clock::now() - call).count());
  }
  // An update of event 3 while it still waits: the newer version goes in.
  Event updated = makeEvent(0, 3, "overtake", 25, 31, 12, 0, 250);
  writer.putEvent(updated);
  DriveTotals totals;
  totals.duration = 99.5;
  totals.distance = 995;
  writer.setTotals(totals);
  writer.commit();
  const double all_ms = std::chrono::duration<double, std::milli>(Clock::now() - before).count();
  std::printf("414 calls into a stalled diary: %.2f ms in all, the slowest %.3f ms\n", all_ms, slowest_ms);
  EXPECT_LT(all_ms, 500) << "the caller waited for the diary";
  EXPECT_FALSE(writer.drain(milliseconds(300))) << "nothing can be written while the diary stalls";
  EXPECT_EQ(writer.driveId(), 0);
  EXPECT_EQ(writer.counts().events_waiting, 10u);

  gate.set(true);
  ASSERT_TRUE(writer.drain(milliseconds(20000)));
  EXPECT_GT(writer.driveId(), 0);
  const WriterCounts c = writer.counts();
  EXPECT_EQ(c.events_waiting, 0u);
  EXPECT_EQ(c.samples_waiting, 0u);
  EXPECT_EQ(c.events_dropped + c.samples_dropped, 0u);
  writer.finish(milliseconds(1000));

  Diary d(path, Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 1u);
  const Drive drive = d.drives()[0];
  EXPECT_EQ(drive.id, writer.driveId());
  EXPECT_EQ(drive.info.vehicle, std::optional<std::string>("van-7"));
  EXPECT_DOUBLE_EQ(drive.totals.distance, 995);
  const std::vector<TrajectorySample> traj = d.trajectory(drive.id);
  ASSERT_EQ(traj.size(), 200u);
  for (std::size_t i = 0; i < traj.size(); i++) EXPECT_DOUBLE_EQ(traj[i].t, i * 0.5);
  const std::vector<Event> events = d.events();
  ASSERT_EQ(events.size(), 10u);
  for (std::size_t i = 0; i < events.size(); i++) {
    EXPECT_EQ(events[i].event_id, i + 1);
    EXPECT_EQ(events[i].drive_id, drive.id);
  }
  EXPECT_EQ(events[2].end_running_ns, updated.end_running_ns);
  EXPECT_EQ(events[2].updates, 1) << "the version that waited was replaced, not written first";
}

TEST(DiaryWriter, AServerDownIsToldOnceRetriedAndNothingIsLost) {
  const std::string path = ppd::test::freshDiaryPath("writer.db");
  Gate gate;
  Notices notices;
  WriterOptions options;
  options.retry_interval = milliseconds(20);
  DiaryWriter writer(gated(path, gate), path, 0, notices.listener(), options);
  writer.beginDrive(driveInfo());
  ASSERT_TRUE(writer.drain(milliseconds(5000)));
  {
    std::lock_guard<std::mutex> lock(gate.m);
    gate.failures = 25;  // a server down for 25 tries
  }
  for (int i = 0; i < 50; i++) {
    writer.addSample(sample(i));
    if (i % 10 == 5) writer.putEvent(makeEvent(0, uint64_t(i / 10 + 1), "overtake", i, i + 1, 10, 0, 10 * i));
    writer.commit();
  }
  writer.addGap([] {
    Gap g;
    g.start_running_ns = 60 * ppd::test::kSecond;
    g.end_running_ns = 62 * ppd::test::kSecond;
    g.reason = "camera lost";
    return g;
  }());
  ASSERT_TRUE(writer.drain(milliseconds(20000)));
  writer.finish(milliseconds(1000));
  EXPECT_EQ(notices.count(WriterNotice::What::Failed), 1) << "one warning per run of failures";
  EXPECT_EQ(notices.count(WriterNotice::What::Recovered), 1);
  EXPECT_GE(writer.counts().events_late, 1u);

  Diary d(path, Diary::Mode::ReadOnly);
  const int64_t drive = d.drives().at(0).id;
  EXPECT_EQ(d.trajectory(drive).size(), 50u);
  EXPECT_EQ(d.events().size(), 5u);
  EXPECT_EQ(d.gaps().size(), 1u);
}

TEST(DiaryWriter, PastItsBoundTheOldestWaitingEventGoesAndIsTold) {
  const std::string path = ppd::test::freshDiaryPath("writer.db");
  Gate gate;
  Notices notices;
  WriterOptions options;
  options.max_events = 3;
  DiaryWriter writer(gated(path, gate), path, 0, notices.listener(), options);
  writer.beginDrive(driveInfo());
  ASSERT_TRUE(writer.drain(milliseconds(5000)));
  writer.putEvent(makeEvent(0, 1, "overtake", 1, 2, 10, 0, 10));
  ASSERT_TRUE(writer.drain(milliseconds(5000)));  // event 1 is written: no bound takes it any more
  gate.set(false);
  for (uint64_t id = 2; id <= 7; id++) writer.putEvent(makeEvent(0, id, "overtake", double(id), id + 1.0, 10, 0, 10.0 * id));
  gate.set(true);
  ASSERT_TRUE(writer.drain(milliseconds(20000)));
  writer.finish(milliseconds(1000));
  Diary d(path, Diary::Mode::ReadOnly);
  std::vector<uint64_t> ids;
  for (const Event& e : d.events()) ids.push_back(e.event_id);
  // Event 2 may have reached the stalled write before the others came;
  // of the rest only the newest three are kept, and 1 was never at risk.
  ASSERT_GE(ids.size(), 4u);
  EXPECT_EQ(ids.front(), 1u);
  EXPECT_EQ(std::vector<uint64_t>(ids.end() - 3, ids.end()), (std::vector<uint64_t>{5, 6, 7}));
  EXPECT_EQ(writer.counts().events_dropped + ids.size(), 7u);
  EXPECT_GE(notices.count(WriterNotice::What::Dropped), 1);
}

TEST(DiaryWriter, ALocationThatCannotBeOpenedIsToldAsFatalAndDrainsAtOnce) {
  Notices notices;
  DiaryWriter writer(nullptr, "/proc/ppd-no-such/diary.db", 0, notices.listener());
  writer.beginDrive(driveInfo());
  writer.putEvent(makeEvent(0, 1, "overtake", 1, 2, 10, 0, 10));
  EXPECT_TRUE(writer.drain(milliseconds(5000))) << "nothing to wait for once the diary cannot be written";
  writer.finish(milliseconds(1000));
  std::lock_guard<std::mutex> lock(notices.m);
  ASSERT_EQ(notices.got.size(), 1u);
  EXPECT_TRUE(notices.got[0].fatal);
  EXPECT_EQ(notices.got[0].kind, DiaryError::Kind::CannotOpen);
}
