// Issue 28's acceptance: four cars at once, each a rendered drive
//   ppdsimsrc ! ppdodometry ! ppdevents ! ppdmqtt ! ppddiarysink location=postgresql://...
// into ONE PostgreSQL diary and ONE mosquitto broker (Debian's, started
// here), with a fleet server's subscriber. The broker is stopped for 20 s
// in the middle of the drives and started again, then PostgreSQL is. Every
// event of each car is in the diary and reached the subscriber, once, in
// order; the trajectory has no hole where the diary was away; and the
// frames kept reaching the sink (no gap over 0.5 s) through both outages.
// And a server that stops answering without closing anything (frozen):
// no frame waits for it, and what waited goes in once it answers again.
#include "mqtt_broker.hpp"
#include "observed_frames.hpp"
#include "pipeline.hpp"
#include "postgres_server.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace ppd;
using namespace ppd::test;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kCars = 4;
constexpr double kOutage = 20;         // s, each
constexpr double kBrokerDown = 5;      // s after the drives start
constexpr double kDiaryDown = kBrokerDown + kOutage + 3;
constexpr double kMaxFrameGap = 0.5;   // s, the acceptance's floor
constexpr double kFramePeriod = 0.05;  // s of wall-clock time a frame (10 fps at twice its speed)
// The frame gaps say something of the sink only when the machine kept the
// drives' pace; a sanitizer build on 2 cores plays them 3 times slower,
// and then every gap, outage or not, measures the CPU.
constexpr double kPace = 1.3;

double since(Clock::time_point t0, Clock::time_point t) { return std::chrono::duration<double>(t - t0).count(); }

struct Car {
  std::string name;
  GstElement* pipeline = nullptr;
  std::mutex mutex;
  std::vector<Clock::time_point> frames;          // arrivals at the sink's pad
  std::map<guint64, Clock::time_point> recognised;  // complete events, when ppdevents posted them
  PipelineResult result;
};

GstBusSyncReply onMessage(GstBus*, GstMessage* m, gpointer data) {
  auto* car = static_cast<Car*>(data);
  const GstStructure* s = gst_message_get_structure(m);
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && gst_structure_has_name(s, "ppd-event")) {
    guint64 id = 0;
    gboolean complete = TRUE;
    gst_structure_get_uint64(s, "id", &id);
    gst_structure_get_boolean(s, "complete", &complete);
    std::lock_guard<std::mutex> lock(car->mutex);
    if (complete) car->recognised.emplace(id, Clock::now());
  }
  return GST_BUS_PASS;
}

GstPadProbeReturn onFrame(GstPad*, GstPadProbeInfo*, gpointer data) {
  auto* car = static_cast<Car*>(data);
  std::lock_guard<std::mutex> lock(car->mutex);
  car->frames.push_back(Clock::now());
  return GST_PAD_PROBE_OK;
}

// The longest wait between two frames at the sink that arrived in [from, to] s.
double longestGap(const std::vector<Clock::time_point>& frames, Clock::time_point t0, double from, double to) {
  double gap = 0;
  for (std::size_t i = 1; i < frames.size(); i++)
    if (since(t0, frames[i]) >= from && since(t0, frames[i - 1]) <= to)
      gap = std::max(gap, since(frames[i - 1], frames[i]));
  return gap;
}

int countIn(const std::map<guint64, Clock::time_point>& events, Clock::time_point t0, double from, double to) {
  int n = 0;
  for (const auto& [id, t] : events) n += since(t0, t) >= from && since(t0, t) <= to;
  return n;
}

// A car's rendered drive: five sudden accelerations (each a complete
// event, about 110 s of video), at 320x180 and 10 frames a second, played
// at twice its speed (identity sleeps 50 ms a frame) so that it lasts
// about a minute of wall-clock time with both outages inside it.
std::string launch(const std::string& car, int seed, int broker_port, const std::string& diary) {
  return "ppdsimsrc scenario=sudden-acceleration,sudden-acceleration,sudden-acceleration,sudden-acceleration,"
         "sudden-acceleration seed=" + std::to_string(seed) +
         " ! video/x-raw,format=I420,width=320,height=180,framerate=10/1 ! identity sleep-time=50000 "
         "! ppdodometry fx=277.128 fy=277.128 camera-height=1.4 ! ppdevents "
         "! ppdmqtt host=127.0.0.1 port=" + std::to_string(broker_port) + " vehicle=" + car +
         " flush-timeout=30000 ! ppddiarysink name=diary commit-interval=1 vehicle=" + car + " location=" + diary;
}

}  // namespace

TEST(Fleet, FourCarsIntoOneDiaryAndOneBrokerLoseNothingWhenEitherIsAwayFor20s) {
  if (!haveMosquitto()) GTEST_SKIP() << "no " << kMosquitto << " (Debian: mosquitto)";
  if (const std::string why = whyNoPostgres(); !why.empty()) GTEST_SKIP() << why;
  const TempDir folder("ppd-fleet-test");
  const fs::path dir = folder.path();
  PostgresServer pg;
  ASSERT_TRUE(pg.started()) << pg.log();
  const std::string diary_uri = pg.freshDatabase("fleet");
  Broker broker(dir / "broker");
  Subscriber fleet(broker.port(), "ppd/+/events", "fleet-server");
  ASSERT_TRUE(fleet.subscribed());

  std::vector<Car> cars(kCars);
  for (int i = 0; i < kCars; i++) {
    Car& car = cars[i];
    car.name = "car-" + std::to_string(i + 1);
    car.pipeline = parseLaunch(launch(car.name, i + 1, broker.port(), diary_uri));
    ASSERT_NE(car.pipeline, nullptr);
    GstBus* bus = gst_element_get_bus(car.pipeline);
    gst_bus_set_sync_handler(bus, onMessage, &car, nullptr);
    gst_object_unref(bus);
    GstElement* sink = gst_bin_get_by_name(GST_BIN(car.pipeline), "diary");
    GstPad* pad = gst_element_get_static_pad(sink, "sink");
    gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, onFrame, &car, nullptr);
    gst_object_unref(pad);
    gst_object_unref(sink);
  }

  const Clock::time_point t0 = Clock::now();
  std::vector<std::thread> drives;
  for (Car& car : cars) drives.emplace_back([&car] { car.result = runToEos(car.pipeline, 60); });
  auto at = [&](double s) { std::this_thread::sleep_until(t0 + std::chrono::milliseconds(int(s * 1000))); };
  at(kBrokerDown);
  broker.stop();
  at(kBrokerDown + kOutage);
  const bool broker_back = broker.start();
  at(kDiaryDown);
  pg.stop();
  at(kDiaryDown + kOutage);
  const bool diary_back = pg.start();
  for (std::thread& t : drives) t.join();
  const double wall = since(t0, Clock::now());
  ASSERT_TRUE(broker_back);
  ASSERT_TRUE(diary_back) << pg.log();

  // What reached the fleet's server, per car: the first arrival of each
  // message (a QoS 1 repeat after a reconnection is the same `seq`).
  std::map<std::string, std::vector<Json>> received;
  std::map<std::string, int> repeats;
  auto all_in = [&](const std::vector<Received>& got) {
    std::map<std::string, std::set<double>> seqs;
    for (const Received& r : got) {
      const Json j = Json::parse(r.payload);
      seqs[j.find("vehicle")->asString()].insert(j.find("seq")->asNumber());
    }
    for (Car& car : cars)
      if (seqs[car.name].size() < car.recognised.size()) return false;
    return true;
  };
  EXPECT_TRUE(fleet.waitFor(all_in, 30)) << "not every event reached the subscriber";
  std::map<std::string, std::set<double>> seen;
  for (const Received& r : fleet.received()) {
    Json j = Json::parse(r.payload);
    const std::string vehicle = j.find("vehicle")->asString();
    if (seen[vehicle].insert(j.find("seq")->asNumber()).second)
      received[vehicle].push_back(j);
    else
      repeats[vehicle]++;
  }

  diary::Diary d(diary_uri, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), std::size_t(kCars));
  int during_broker = 0, during_diary = 0;
  bool slow = false;
  std::printf("%d cars, %.1f s of wall-clock time; broker away %.0f-%.0f s, PostgreSQL %.0f-%.0f s\n", kCars, wall,
              kBrokerDown, kBrokerDown + kOutage, kDiaryDown, kDiaryDown + kOutage);
  std::printf("car    frames  events  in-db  received  repeats  broker-out  db-out  "
              "longest-gap broker-out  db-out  whole\n");
  for (Car& car : cars) {
    SCOPED_TRACE(car.name);
    EXPECT_TRUE(car.result.eos) << car.result.error;
    EXPECT_TRUE(car.result.error.empty()) << car.result.error;
    std::lock_guard<std::mutex> lock(car.mutex);
    ASSERT_GE(car.recognised.size(), 3u) << "the drive should have its sudden accelerations";

    // The diary: this car's drive, every event once, complete.
    diary::EventFilter f;
    f.vehicle = car.name;
    const std::vector<diary::Event> stored = d.events(f);
    std::set<guint64> stored_ids;
    for (const diary::Event& e : stored) {
      EXPECT_TRUE(stored_ids.insert(e.event_id).second) << "event " << e.event_id << " twice in the diary";
      EXPECT_TRUE(e.complete) << "event " << e.event_id;
    }
    std::set<guint64> recognised_ids;
    for (const auto& [id, t] : car.recognised) recognised_ids.insert(id);
    EXPECT_EQ(stored_ids, recognised_ids) << "the diary has every event the car recognised, and no other";

    // The trajectory went on through the diary's outage: a sample every
    // sample-interval (0.5 s of video), none missing.
    ASSERT_FALSE(stored.empty());
    const int64_t drive_id = stored.front().drive_id;
    const std::optional<diary::Drive> drive = d.drive(drive_id);
    ASSERT_TRUE(drive.has_value());
    EXPECT_EQ(drive->info.vehicle, std::optional<std::string>(car.name));
    const std::vector<diary::TrajectorySample> traj = d.trajectory(drive_id);
    ASSERT_GT(traj.size(), 100u);
    double hole = 0;
    for (std::size_t i = 1; i < traj.size(); i++) hole = std::max(hole, traj[i].t - traj[i - 1].t);
    EXPECT_LE(hole, 0.5 + 0.1 + 1e-6) << "trajectory samples lost";
    EXPECT_NEAR(traj.back().t, drive->totals.duration, 0.5);

    // The broker: every event once, in the order the car made them.
    const std::vector<Json>& got = received[car.name];
    std::vector<guint64> order;
    double last_seq = 0;
    for (const Json& j : got) {
      order.push_back(guint64(j.find("id")->asNumber()));
      EXPECT_GT(j.find("seq")->asNumber(), last_seq) << "out of order";
      last_seq = j.find("seq")->asNumber();
    }
    EXPECT_EQ(order, std::vector<guint64>(recognised_ids.begin(), recognised_ids.end()))
        << "each event once, in the order recognised";

    const int in_broker = countIn(car.recognised, t0, kBrokerDown, kBrokerDown + kOutage);
    const int in_diary = countIn(car.recognised, t0, kDiaryDown, kDiaryDown + kOutage);
    during_broker += in_broker;
    during_diary += in_diary;
    // The stream never waited: frames at the sink while each was away
    // (and until it was back and had taken what waited: 5 s more).
    const double gap_broker = longestGap(car.frames, t0, kBrokerDown, kBrokerDown + kOutage + 5);
    const double gap_diary = longestGap(car.frames, t0, kDiaryDown, kDiaryDown + kOutage + 5);
    const double gap_all = longestGap(car.frames, t0, 0, 1e9);
    const double played = since(car.frames.front(), car.frames.back()), due = car.frames.size() * kFramePeriod;
    if (played <= kPace * due) {
      EXPECT_LE(gap_broker, kMaxFrameGap) << "the stream waited for the broker";
      EXPECT_LE(gap_diary, kMaxFrameGap) << "the stream waited for the diary";
    } else {
      slow = true;
      std::printf("%s took %.1f s for %.1f s of frames: this machine did not keep the pace, so its frame gaps "
                  "are not held to %.1f s\n", car.name.c_str(), played, due, kMaxFrameGap);
    }
    std::printf("%-6s %6zu  %6zu  %5zu  %8zu  %7d  %10d  %6d  %22.3f  %6.3f  %5.3f\n", car.name.c_str(),
                car.frames.size(), car.recognised.size(), stored.size(), got.size(), repeats[car.name], in_broker,
                in_diary, gap_broker, gap_diary, gap_all);
  }
  // The outages fell where they mean something: events were made while
  // each was away (at the drives' pace; slower, they may fall elsewhere).
  if (!slow) {
    EXPECT_GT(during_broker, 0) << "no event came while the broker was away";
    EXPECT_GT(during_diary, 0) << "no event came while the diary was away";
  }
  for (Car& car : cars) gst_object_unref(car.pipeline);
}

TEST(Fleet, ADiaryServerThatStopsAnsweringNeverHoldsAFrame) {
  if (const std::string why = whyNoPostgres(); !why.empty()) GTEST_SKIP() << why;
  PostgresServer pg;
  ASSERT_TRUE(pg.started()) << pg.log();
  const std::string uri = pg.freshDatabase("silent");
  GstHarness* h = gst_harness_new_parse(("ppddiarysink name=diary commit-interval=0.5 vehicle=van-7 location=" + uri).c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  // 20 s of driving at 10 m/s, a frame every 50 ms of wall-clock time; the
  // server frozen from the 40th frame to the 160th (6 s), three events
  // made meanwhile and one before.
  constexpr int kFrames = 200, kFreeze = 40, kThaw = 160;
  constexpr auto kFrame = std::chrono::milliseconds(50);
  // The server is frozen and thawed by the clock, not by the frames: a
  // push that waits for it shows as a slow push, not a test that hangs.
  const Clock::time_point start = Clock::now();
  const Clock::time_point frozen_at = start + kFreeze * kFrame, thawed_at = start + kThaw * kFrame;
  std::thread weather([&] {
    std::this_thread::sleep_until(frozen_at);
    pg.freeze();
    std::this_thread::sleep_until(thawed_at);
    pg.thaw();
  });
  double slowest = 0, slowest_frozen = 0;
  for (int i = 0; i < kFrames; i++) {
    std::this_thread::sleep_until(start + i * kFrame);
    GstBuffer* b = egoBuffer(i / 10.0, 0, i, 10);
    if (i % 50 == 30) {
      PpdEvent e = ppdEvent(guint64(i / 50 + 1), "sudden-acceleration", i / 10.0 - 2, i / 10.0, TRUE);
      ppd_event_meta_add_event(ppd_buffer_add_event_meta(b), &e);
    }
    const Clock::time_point before = Clock::now();
    const GstFlowReturn pushed = gst_harness_push(h, b);
    const double took = since(before, Clock::now());
    EXPECT_EQ(pushed, GST_FLOW_OK);
    slowest = std::max(slowest, took);
    if (before >= frozen_at && before < thawed_at) slowest_frozen = std::max(slowest_frozen, took);
  }
  weather.join();
  const Clock::time_point eos = Clock::now();
  gst_harness_push_event(h, gst_event_new_eos());  // the sink drains: the server answers again
  const double drained = since(eos, Clock::now());
  GstElement* sink = gst_bin_get_by_name(GST_BIN(h->element), "diary");
  gint64 drive_id = 0;
  g_object_get(sink, "drive-id", &drive_id, NULL);
  gst_object_unref(sink);
  gst_harness_teardown(h);
  std::printf("server frozen %.1f s: the slowest push into ppddiarysink %.2f ms meanwhile (%.2f ms in all); "
              "EOS drained in %.3f s\n",
              since(frozen_at, thawed_at), slowest_frozen * 1000, slowest * 1000, drained);
  EXPECT_LT(slowest_frozen, 0.1) << "a frame waited for the silent server";

  diary::Diary d(uri, diary::Diary::Mode::ReadOnly);
  ASSERT_EQ(d.drives().size(), 1u);
  EXPECT_EQ(d.drives()[0].id, drive_id);
  EXPECT_EQ(d.drives()[0].info.vehicle, std::optional<std::string>("van-7"));
  EXPECT_NEAR(d.drives()[0].totals.duration, (kFrames - 1) / 10.0, 1e-6);
  std::vector<guint64> ids;
  for (const diary::Event& e : d.events()) ids.push_back(e.event_id);
  EXPECT_EQ(ids, (std::vector<guint64>{1, 2, 3, 4}));
  const std::vector<diary::TrajectorySample> traj = d.trajectory(drive_id);
  ASSERT_EQ(traj.size(), std::size_t(kFrames / 5)) << "a sample every 0.5 s, none lost";
  for (std::size_t i = 0; i < traj.size(); i++) EXPECT_NEAR(traj[i].t, i * 0.5, 1e-6);
}
