// ppd-bench-fleet: several cars publishing to one MQTT broker at once, the
// broker stopped for a while in the middle of their drives (issue 28's
// acceptance, the broker half). Each car is a pipeline
//   appsrc (observed frames at their real rate) ! ppdevents ! ppdmqtt ! fakesink
// fed from the events library's scenarios through the noise model, so the
// cars recognise real events without rendering video. A real mosquitto
// (Debian's) on a free port; a fleet server's persistent subscriber.
//
//   ppd-bench-fleet [--cars 4] [--outage 20] [--outage-at 25] [--diary LOCATION]
//
// With --diary (an SQLite file or a postgresql:// URI) each car ends in
// `ppddiarysink vehicle=car-N` into that one diary instead of fakesink,
// and the events each car's drive has there are counted too.
//
// Prints per car: events recognised, events received (once each by seq),
// whether they came in order, repeats (QoS 1 after a reconnection), and the
// longest wall-clock gap between two frames leaving ppdmqtt: the stream
// must never wait for the broker.
#include "mqtt_broker.hpp"
#include "observed_frames.hpp"

#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"

#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <ppd/ppdmeta.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace ppd;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Car {
  std::string name;
  std::vector<ev::FrameObs> frames;
  std::set<guint64> recognised;
  std::vector<Clock::time_point> recognised_at;
  double max_gap_s = 0;
  Clock::time_point last_frame{};
  bool error = false;
  std::mutex mutex;
};

GstBusSyncReply onMessage(GstBus*, GstMessage* m, gpointer data) {
  auto* car = static_cast<Car*>(data);
  const GstStructure* s = gst_message_get_structure(m);
  PpdEvent e;
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && ppd_event_from_structure(s, &e)) {
    std::lock_guard<std::mutex> lock(car->mutex);
    if (car->recognised.insert(e.id).second) car->recognised_at.push_back(Clock::now());
  }
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) car->error = true;
  return GST_BUS_PASS;
}

GstPadProbeReturn onFrame(GstPad*, GstPadProbeInfo*, gpointer data) {
  auto* car = static_cast<Car*>(data);
  const Clock::time_point now = Clock::now();
  if (car->last_frame != Clock::time_point{})
    car->max_gap_s = std::max(car->max_gap_s, std::chrono::duration<double>(now - car->last_frame).count());
  car->last_frame = now;
  return GST_PAD_PROBE_OK;
}

// One car's drive, frames pushed at the times they were recorded.
void drive(Car& car, int port, const std::string& diary) {
  const std::string last = diary.empty() ? "fakesink name=sink sync=false"
                                         : "ppddiarysink name=sink vehicle=" + car.name + " location=" + diary;
  const std::string launch = "appsrc name=src is-live=true format=time "
                             "caps=video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1 ! ppdevents ! "
                             "ppdmqtt host=127.0.0.1 port=" + std::to_string(port) + " vehicle=" + car.name +
                             " flush-timeout=60000 ! " + last;
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(launch.c_str(), &err);
  if (!p) {
    std::fprintf(stderr, "%s: %s\n", car.name.c_str(), err ? err->message : "no pipeline");
    car.error = true;
    return;
  }
  GstBus* bus = gst_element_get_bus(p);
  gst_bus_set_sync_handler(bus, onMessage, &car, nullptr);
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, onFrame, &car, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  gst_element_set_state(p, GST_STATE_PLAYING);
  const Clock::time_point start = Clock::now();
  for (const ev::FrameObs& f : car.frames) {
    std::this_thread::sleep_until(start + std::chrono::milliseconds(std::llround(f.t * 1000)));
    if (gst_app_src_push_buffer(GST_APP_SRC(src), test::observedBuffer(f)) != GST_FLOW_OK) break;
  }
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  GstMessage* done = gst_bus_timed_pop_filtered(bus, 120 * GST_SECOND,
                                                GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  if (!done || GST_MESSAGE_TYPE(done) == GST_MESSAGE_ERROR) car.error = true;
  if (done) gst_message_unref(done);
  gst_element_set_state(p, GST_STATE_NULL);  // ppdmqtt's stop: what is queued goes now
  gst_object_unref(src);
  gst_object_unref(bus);
  gst_object_unref(p);
}

std::vector<ev::FrameObs> driveOf(int car) {
  std::vector<ev::FrameObs> frames;
  for (const char* name : {"sudden-stop-vehicle", "sudden-stop-pedestrian", "sudden-acceleration", "long-stopping"}) {
    const double shift = frames.empty() ? 0 : frames.back().t + 0.1;
    for (ev::FrameObs f : ev::observeScenario(std::string(PPD_SCENARIO_SOURCE_DIR) + "/" + name + ".json",
                                              uint64_t(11 + car), ev::NoiseModel(), 10)
                              .frames) {
      f.t += shift;
      frames.push_back(f);
    }
  }
  return frames;
}

}  // namespace

int main(int argc, char** argv) {
  int cars = 4;
  double outage = 20, outage_at = 25;
  std::string diary;
  for (int i = 1; i < argc; i++) {
    if (i + 1 < argc && !std::strcmp(argv[i], "--cars")) cars = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--outage")) outage = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--outage-at")) outage_at = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--diary")) diary = argv[++i];
    else {
      std::fprintf(stderr, "usage: ppd-bench-fleet [--cars 4] [--outage 20] [--outage-at 25] [--diary LOCATION]\n");
      return 2;
    }
  }
  if (!test::haveMosquitto()) {
    std::fprintf(stderr, "ppd-bench-fleet: skipped: no %s (Debian: mosquitto)\n", test::kMosquitto);
    return 77;
  }
  gst_init(&argc, &argv);
  char tmpl[] = "/tmp/ppd-bench-fleet-XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  test::Broker broker(dir / "broker");
  test::Subscriber server(broker.port(), "ppd/#", "fleet-server");
  std::vector<std::unique_ptr<Car>> fleet;
  for (int c = 0; c < cars; c++) {
    fleet.push_back(std::make_unique<Car>());
    fleet.back()->name = "car-" + std::to_string(c + 1);
    fleet.back()->frames = driveOf(c);
  }
  std::printf("%d cars, %.0f s drives at their real rate; the broker stopped at %.0f s for %.0f s\n", cars,
              fleet[0]->frames.back().t, outage_at, outage);
  std::fflush(stdout);
  std::vector<std::thread> threads;
  for (auto& car : fleet) threads.emplace_back(drive, std::ref(*car), broker.port(), diary);
  std::this_thread::sleep_for(std::chrono::milliseconds(std::llround(outage_at * 1000)));
  broker.stop();
  const Clock::time_point down = Clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(std::llround(outage * 1000)));
  const bool back = broker.start();
  const Clock::time_point up = Clock::now();
  for (std::thread& t : threads) t.join();
  // Every car's drive end, or a minute.
  server.waitFor([cars](const std::vector<test::Received>& got) {
    int ends = 0;
    for (const test::Received& r : got) ends += r.payload.find("\"state\":\"end\"") != std::string::npos;
    return ends >= cars;
  }, 60);

  std::map<std::string, std::vector<Json>> events;
  for (const test::Received& r : server.received()) {
    const std::size_t a = r.topic.find('/'), b = r.topic.rfind('/');
    if (r.topic.substr(b + 1) == "events") events[r.topic.substr(a + 1, b - a - 1)].push_back(Json::parse(r.payload));
  }
  std::unique_ptr<diary::Diary> written;
  if (!diary.empty()) {
    try {
      written = std::make_unique<diary::Diary>(diary, diary::Diary::Mode::ReadOnly);
    } catch (const diary::DiaryError& e) {
      std::fprintf(stderr, "ppd-bench-fleet: %s\n", e.what());
    }
  }
  std::printf("%-8s %10s %13s %9s %8s %8s %12s%s\n", "car", "recognised", "in the outage", "received", "in order",
              "repeats", "max gap s", diary.empty() ? "" : "  in the diary");
  bool all = back && (diary.empty() || written);
  for (auto& car : fleet) {
    std::set<double> seqs;
    bool ordered = true;
    int repeats = 0;
    double last = 0;
    std::set<guint64> got;
    for (const Json& e : events[car->name]) {
      const double seq = e.find("seq")->asNumber();
      if (!seqs.insert(seq).second) {
        repeats++;
        continue;
      }
      ordered = ordered && seq > last;
      last = seq;
      got.insert(guint64(e.find("id")->asNumber()));
    }
    const bool complete = got == car->recognised;
    all = all && complete && ordered && !car->error && car->max_gap_s <= 0.5;
    int in_outage = 0;
    for (const Clock::time_point& t : car->recognised_at) in_outage += t >= down && t <= up;
    std::string stored;
    if (written) {
      diary::EventFilter f;
      f.vehicle = car->name;
      std::set<guint64> ids;
      for (const diary::Event& e : written->events(f)) ids.insert(e.event_id);
      all = all && ids == car->recognised;
      stored = "  " + std::to_string(ids.size()) + (ids == car->recognised ? "" : " (NOT the recognised)");
    }
    std::printf("%-8s %10zu %13d %9zu %8s %8d %12.3f%s%s\n", car->name.c_str(), car->recognised.size(), in_outage,
                got.size(), ordered ? "yes" : "NO", repeats, car->max_gap_s, stored.c_str(),
                car->error ? "  (pipeline error)" : "");
  }
  std::printf("%s\n", all ? "every event delivered, in order, no frame held back over 0.5 s"
                          : "NOT every event delivered in order without holding the stream");
  fs::remove_all(dir);
  return all ? 0 : 1;
}
