// The car's side of a fleet: the outbox (order, acknowledgements, its
// bound, its spool across restarts and torn writes) and the MQTT publisher
// against a real broker (Debian's mosquitto), started and stopped here.
#include "mqtt_broker.hpp"

#include "ppd/fleet/mqtt_publisher.hpp"
#include "ppd/fleet/outbox.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

using namespace ppd;
using namespace ppd::fleet;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const char* name) {
  char tmpl[] = "/tmp/ppd-fleet-test-XXXXXX";
  const fs::path d = fs::path(mkdtemp(tmpl)) / name;
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Outbox, KeepsOrderUntilAcknowledged) {
  Outbox box;
  EXPECT_EQ(box.push("a", "1"), 1u);
  EXPECT_EQ(box.push("a", "2"), 2u);
  EXPECT_EQ(box.push("b", "3", true), 3u);
  ASSERT_TRUE(box.front());
  EXPECT_EQ(box.front()->payload, "1");
  box.acknowledge(1);
  EXPECT_EQ(box.front()->seq, 2u);
  box.acknowledge(1);  // again: nothing
  EXPECT_EQ(box.size(), 2u);
  box.acknowledge(3);
  EXPECT_FALSE(box.front());
  EXPECT_EQ(box.nextSeq(), 4u);
}

TEST(Outbox, PastItsCapacityTheOldestGo) {
  Outbox box("", 3);
  for (int i = 1; i <= 5; i++) box.push("t", std::to_string(i));
  EXPECT_EQ(box.size(), 3u);
  EXPECT_EQ(box.dropped(), 2u);
  EXPECT_EQ(box.front()->payload, "3");
}

TEST(Outbox, TheSpoolKeepsWhatWasNotAcknowledgedAcrossRestarts) {
  const fs::path spool = freshDir("spool") / "car.outbox";
  {
    Outbox box(spool.string());
    box.push("ppd/car/events", "{\"id\":1}");
    box.push("ppd/car/events", "{\"id\":2}");
    box.push("ppd/car/status", "online", true);
    box.acknowledge(1);
  }
  // A crash in the middle of a line: that line is no message.
  std::ofstream(spool, std::ios::app) << "{\"seq\":9,\"topic\":\"ppd/car/ev";
  {
    Outbox box(spool.string());
    ASSERT_EQ(box.size(), 2u);
    EXPECT_EQ(box.front()->seq, 2u);
    EXPECT_EQ(box.front()->payload, "{\"id\":2}");
    EXPECT_EQ(box.nextSeq(), 4u);
    box.acknowledge(3);
    EXPECT_EQ(box.push("ppd/car/events", "{\"id\":4}"), 4u);
    box.acknowledge(4);
  }
  Outbox box(spool.string());
  EXPECT_EQ(box.size(), 0u);
  EXPECT_EQ(box.nextSeq(), 5u) << "the sequence goes on across runs";
}

TEST(Outbox, TheSpoolStaysTheSizeOfWhatIsPending) {
  const fs::path spool = freshDir("compact") / "car.outbox";
  Outbox box(spool.string(), 100);
  for (int i = 0; i < 1000; i++) {
    const std::uint64_t seq = box.push("ppd/car/events", std::string(100, 'x'));
    box.acknowledge(seq);
  }
  EXPECT_LT(fs::file_size(spool), 50u * 1024) << "1000 messages of 100 bytes (150 kB of journal), all acknowledged";
}

class MqttPublisherTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::haveMosquitto()) GTEST_SKIP() << "no " << test::kMosquitto << " (Debian: mosquitto)";
    dir_ = freshDir("broker");
  }
  fs::path dir_;
};

// The payloads "0".."n-1" as the subscriber saw them on `topic`, in order.
std::vector<int> numbersOn(const std::vector<test::Received>& got, const std::string& topic) {
  std::vector<int> out;
  for (const test::Received& r : got)
    if (r.topic == topic) out.push_back(std::stoi(r.payload));
  return out;
}

// Each number from 0 to n-1 at least once, each first seen after the one
// before; returns how many were seen again.
int checkOrder(const std::vector<int>& seen, int n) {
  std::vector<bool> have(std::size_t(n), false);
  int next = 0, repeats = 0;
  for (const int v : seen) {
    if (v < next) {
      repeats++;  // a message sent again after a reconnection
      continue;
    }
    EXPECT_EQ(v, next) << "out of order";
    next = v + 1;
  }
  EXPECT_EQ(next, n) << "not all arrived";
  return repeats;
}

TEST_F(MqttPublisherTest, EverythingArrivesInOrderWhenTheBrokerIsLateAndWhenItGoesAway) {
  test::Broker broker(dir_);
  const int port = broker.port();
  test::Subscriber fleet(port, "ppd/car/events", "fleet-server");
  ASSERT_TRUE(fleet.subscribed());
  broker.stop();
  Outbox box;
  MqttSettings s;
  s.host = "127.0.0.1";
  s.port = port;
  s.status_topic = "ppd/car/status";
  // The broker is down when the car starts: the first messages wait.
  MqttPublisher pub(s, box);
  for (int i = 0; i < 20; i++) box.push("ppd/car/events", std::to_string(i)), pub.wake();
  EXPECT_FALSE(pub.connected());
  EXPECT_EQ(box.size(), 20u);
  ASSERT_TRUE(broker.start());
  ASSERT_TRUE(pub.drain(20000)) << box.size() << " messages never acknowledged";
  for (int i = 20; i < 30; i++) box.push("ppd/car/events", std::to_string(i)), pub.wake();
  broker.stop();  // and goes away in the middle of the drive
  for (int i = 30; i < 45; i++) box.push("ppd/car/events", std::to_string(i)), pub.wake();
  ASSERT_TRUE(broker.start());
  for (int i = 45; i < 60; i++) box.push("ppd/car/events", std::to_string(i)), pub.wake();
  ASSERT_TRUE(pub.drain(30000)) << box.size() << " messages never acknowledged";
  ASSERT_TRUE(fleet.waitFor([](const auto& g) { return !numbersOn(g, "ppd/car/events").empty() &&
                                                       numbersOn(g, "ppd/car/events").back() == 59; }, 20));
  // QoS 1 is at least once on each leg: the broker may deliver again what
  // its subscriber had not acknowledged when it stopped. Consumers drop a
  // repeat by the message's seq (docs/fleet.md); the order holds.
  const int repeats = checkOrder(numbersOn(fleet.received(), "ppd/car/events"), 60);
  std::printf("60 messages through two outages, %d repeats\n", repeats);
  test::Subscriber status(port, "ppd/car/status");
  ASSERT_TRUE(status.waitFor([](const auto& g) { return !g.empty(); }, 10));
  EXPECT_EQ(status.received().back().payload, "online");
}

TEST_F(MqttPublisherTest, AStopLeavesOfflineRetainedForWhoeverAsksLater) {
  test::Broker broker(dir_);
  Outbox box;
  MqttSettings s;
  s.host = "127.0.0.1";
  s.port = broker.port();
  s.status_topic = "ppd/car/status";
  {
    MqttPublisher pub(s, box);
    test::Subscriber sub(broker.port(), "ppd/car/status");
    ASSERT_TRUE(sub.waitFor([](const auto& g) { return !g.empty() && g.back().payload == "online"; }, 15));
  }
  test::Subscriber late(broker.port(), "ppd/car/status");
  ASSERT_TRUE(late.waitFor([](const auto& g) { return !g.empty(); }, 15));
  EXPECT_EQ(late.received().back().payload, "offline");
  EXPECT_TRUE(late.received().back().retained);
}
