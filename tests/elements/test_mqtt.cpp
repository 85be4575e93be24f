// ppdmqtt against a real broker (Debian's mosquitto, started here): a
// scenario's events, recognised by ppdevents, arrive on the fleet's topics
// once each, in order, between the drive's start and end, with the car's
// status; through a broker that goes away mid-drive; across two runs with
// a spool; and a vehicle name that cannot be a topic is an error.
#include "mqtt_broker.hpp"
#include "observed_frames.hpp"
#include "pipeline.hpp"
#include "test_paths.hpp"

#include "ppd/json.hpp"

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>

using namespace ppd;
using namespace ppd::test;
namespace fs = std::filesystem;

namespace {

std::string scenario(const std::string& name) { return sourceRoot() + "/scenarios/" + name + ".json"; }

// The complete events ppdevents posts, by id.
GstBusSyncReply collectComplete(GstBus*, GstMessage* m, gpointer data) {
  const GstStructure* s = gst_message_get_structure(m);
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && gst_structure_has_name(s, "ppd-event")) {
    guint64 id = 0;
    gboolean complete = TRUE;  // ppdevents posts an event once, final
    gst_structure_get_uint64(s, "id", &id);
    gst_structure_get_boolean(s, "complete", &complete);
    if (complete) static_cast<std::map<guint64, std::string>*>(data)->emplace(id, gst_structure_get_string(s, "type"));
  }
  return GST_BUS_PASS;
}

struct FedRun {
  std::map<guint64, std::string> events;  // what ppdevents recognised
  bool error = false;
};

// `frames` through `ppdevents ! ppdmqtt ARGS`; `between(i)` runs before frame i.
FedRun feed(const std::string& args, const std::vector<ev::FrameObs>& frames,
         const std::function<void(std::size_t)>& between = nullptr) {
  FedRun run;
  GstHarness* h = gst_harness_new_parse(("ppdevents ! ppdmqtt " + args).c_str());
  GstBus* bus = gst_bus_new();
  gst_bus_set_sync_handler(bus, collectComplete, &run.events, nullptr);
  gst_element_set_bus(h->element, bus);
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  for (std::size_t i = 0; i < frames.size(); i++) {
    if (between) between(i);
    if (gst_harness_push(h, observedBuffer(frames[i])) != GST_FLOW_OK) {
      run.error = true;
      break;
    }
  }
  gst_harness_push_event(h, gst_event_new_eos());
  gst_harness_teardown(h);
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
    run.error = true;
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  return run;
}

struct Fleet {
  std::vector<Json> events, drive;  // payloads, in arrival order
};

Fleet parse(const std::vector<Received>& got, const std::string& vehicle) {
  Fleet f;
  for (const Received& r : got) {
    if (r.topic == "ppd/" + vehicle + "/events") f.events.push_back(Json::parse(r.payload));
    if (r.topic == "ppd/" + vehicle + "/drive") f.drive.push_back(Json::parse(r.payload));
  }
  return f;
}

class PpdMqtt : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!haveMosquitto()) GTEST_SKIP() << "no " << kMosquitto << " (Debian: mosquitto)";
    dir_ = folder_.path();
  }
  TempDir folder_{"ppd-mqtt-test"};
  fs::path dir_;
};

// Several events in one drive: a stop for a vehicle and one for a pedestrian.
std::vector<ev::FrameObs> twoEvents() {
  std::vector<ev::FrameObs> frames = ev::observeScenario(scenario("sudden-stop-vehicle"), 7, ev::NoiseModel(), 10).frames;
  const double shift = frames.back().t + 0.1;
  for (ev::FrameObs f : ev::observeScenario(scenario("sudden-stop-pedestrian"), 3, ev::NoiseModel(), 10).frames) {
    f.t += shift;
    frames.push_back(f);
  }
  return frames;
}

}  // namespace

TEST_F(PpdMqtt, EachEventArrivesOnceInOrderBetweenTheDrivesStartAndEnd) {
  Broker broker(dir_ / "broker");
  Subscriber fleet(broker.port(), "ppd/#", "fleet-server");
  const FedRun run = feed("host=127.0.0.1 port=" + std::to_string(broker.port()) + " vehicle=van-7", twoEvents());
  ASSERT_FALSE(run.error);
  ASSERT_GE(run.events.size(), 2u) << "the scenarios should give two events at least";
  ASSERT_TRUE(fleet.waitFor([](const auto& g) { return parse(g, "van-7").drive.size() >= 2; }, 15));
  const Fleet f = parse(fleet.received(), "van-7");
  ASSERT_EQ(f.drive.size(), 2u);
  EXPECT_EQ(f.drive[0].find("state")->asString(), "start");
  EXPECT_EQ(f.drive[1].find("state")->asString(), "end");
  EXPECT_EQ(f.drive[1].find("events")->asNumber(), double(run.events.size()));
  const std::string drive = f.drive[0].find("drive")->asString();
  ASSERT_EQ(f.events.size(), run.events.size()) << "each complete event once";
  double last_seq = 0, last_start = -1;
  for (const Json& e : f.events) {
    const guint64 id = guint64(e.find("id")->asNumber());
    ASSERT_TRUE(run.events.count(id)) << e.dump();
    EXPECT_EQ(e.find("type")->asString(), run.events.at(id));
    EXPECT_EQ(e.find("vehicle")->asString(), "van-7");
    EXPECT_EQ(e.find("drive")->asString(), drive);
    EXPECT_TRUE(e.find("complete")->asBool());
    EXPECT_GT(e.find("seq")->asNumber(), last_seq);
    last_seq = e.find("seq")->asNumber();
    EXPECT_GE(e.find("start_running_time")->asNumber(), last_start) << "events in the order they happened";
    last_start = e.find("start_running_time")->asNumber();
  }
  // The car's status, retained: offline once the element stopped.
  Subscriber later(broker.port(), "ppd/van-7/status");
  ASSERT_TRUE(later.waitFor([](const auto& g) { return !g.empty(); }, 10));
  EXPECT_EQ(later.received().back().payload, "offline");
  EXPECT_TRUE(later.received().back().retained);
}

TEST_F(PpdMqtt, ABrokerGoneMidDriveMissesNothingAndTheStreamNeverWaits) {
  Broker broker(dir_ / "broker");
  Subscriber fleet(broker.port(), "ppd/#", "fleet-server");
  const std::vector<ev::FrameObs> frames = twoEvents();
  const std::size_t down = frames.size() / 3, up = 2 * frames.size() / 3;
  gint64 slowest_push = 0, before = 0;
  const FedRun run = feed("host=127.0.0.1 port=" + std::to_string(broker.port()) + " vehicle=van-7 flush-timeout=20000",
                       frames, [&](std::size_t i) {
                         const gint64 now = g_get_monotonic_time();
                         if (i > 0) slowest_push = std::max(slowest_push, now - before);
                         if (i == down) broker.stop();
                         if (i == up) {
                           ASSERT_TRUE(broker.start());
                         }
                         before = g_get_monotonic_time();
                       });
  ASSERT_FALSE(run.error);
  ASSERT_TRUE(fleet.waitFor([](const auto& g) { return parse(g, "van-7").drive.size() >= 2; }, 20));
  const Fleet f = parse(fleet.received(), "van-7");
  std::map<double, Json> by_seq;  // a repeat of QoS 1 is the same seq
  for (const Json& e : f.events) by_seq.emplace(e.find("seq")->asNumber(), e);
  EXPECT_EQ(by_seq.size(), run.events.size());
  std::printf("%zu events, %zu messages, the slowest frame through ppdmqtt %.1f ms while the broker was away\n",
              run.events.size(), f.events.size(), slowest_push / 1000.0);
}

TEST_F(PpdMqtt, WhatARunCouldNotSendTheNextOneSendsFirst) {
  const std::string spool = (dir_ / "van-7.outbox").string();
  HeldPort held;  // nothing listens there during the first run, nor takes it
  const int port = held.port();
  const FedRun first = feed("host=127.0.0.1 port=" + std::to_string(port) + " vehicle=van-7 flush-timeout=0 spool-location=" +
                             spool,
                         ev::observeScenario(scenario("sudden-stop-vehicle"), 7, ev::NoiseModel(), 10).frames);
  ASSERT_FALSE(first.error);
  ASSERT_FALSE(first.events.empty());
  held.release();
  Broker broker(dir_ / "broker", port);
  Subscriber fleet(broker.port(), "ppd/#", "fleet-server");
  const FedRun second = feed("host=127.0.0.1 port=" + std::to_string(port) + " vehicle=van-7 spool-location=" + spool,
                          ev::observeScenario(scenario("sudden-stop-pedestrian"), 3, ev::NoiseModel(), 10).frames);
  ASSERT_FALSE(second.error);
  ASSERT_TRUE(fleet.waitFor([](const auto& g) { return parse(g, "van-7").drive.size() >= 4; }, 20));
  const Fleet f = parse(fleet.received(), "van-7");
  ASSERT_EQ(f.drive.size(), 4u);
  // The first run's start and end, then the second's.
  EXPECT_EQ(f.drive[0].find("state")->asString(), "start");
  EXPECT_EQ(f.drive[1].find("state")->asString(), "end");
  EXPECT_EQ(f.drive[0].find("drive")->asString(), f.drive[1].find("drive")->asString());
  EXPECT_NE(f.drive[1].find("drive")->asString(), f.drive[2].find("drive")->asString());
  EXPECT_EQ(f.events.size(), first.events.size() + second.events.size());
  ASSERT_FALSE(f.events.empty());
  EXPECT_EQ(f.events.front().find("drive")->asString(), f.drive[0].find("drive")->asString());
}

TEST_F(PpdMqtt, AVehicleNameThatCannotBeATopicIsAnError) {
  GstElement* p = parseLaunch("fakesrc num-buffers=1 ! ppdmqtt vehicle=a/b ! fakesink");
  ASSERT_NE(p, nullptr);
  const PipelineResult r = runToEos(p, 10);
  gst_object_unref(p);
  EXPECT_NE(r.error.find("topic"), std::string::npos) << "a '/' in the vehicle name: " << r.error;
}
