// ppdevents: events recognised from ego-motion and track metas, attached as
// PpdEventMeta and posted as ppd-event messages within 2 s of their end;
// missing ego motion and a corrupt model handled; and a user-taught event
// (ppd-train) found in unseen drives.
#include "bus_harness.hpp"
#include "observed_frames.hpp"
#include "pipeline.hpp"
#include "test_paths.hpp"

#include "ppd/events/evaluation.hpp"
#include "ppd/events/recogniser.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/events/trajectories.hpp"
#include "ppd/sim/drive.hpp"

#include <ppd/ppdmeta.h>
#include <ppd/ppdmeta.hpp>

#include <gst/check/gstharness.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

using namespace ppd;
using namespace ppd::test;

namespace {

std::string scenario(const std::string& name) { return sourceRoot() + "/scenarios/" + name + ".json"; }

struct Seen {
  std::string type;
  double start, end, confidence, at;  // s; `at`: pts of the buffer that carried it
  guint n_actors;
  PpdObjectClass cause;
  double stop_distance;
};

struct Output {
  std::vector<Seen> metas;
  std::vector<GstStructure*> messages;
  std::vector<guint64> announced;  // ids of the custom ppd-event events sent downstream
  int warnings = 0, buffers = 0;
  ~Output() {
    for (GstStructure* s : messages) gst_structure_free(s);
  }
};

// Feeds a clip's frames as buffers carrying the metas ppdodometry and
// ppdtrack would attach, then EOS.
void feed(const std::string& launch, const std::vector<ev::FrameObs>& frames, Output& run, bool with_metas = true) {
  BusHarness harness(gst_harness_new_parse(launch.c_str()),
                     "video/x-raw,format=GRAY8,width=16,height=16,framerate=10/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  for (const ev::FrameObs& f : frames) {
    GstBuffer* b = nullptr;
    if (with_metas) {
      b = test::observedBuffer(f);
    } else {
      b = gst_buffer_new_allocate(nullptr, 64, nullptr);
      GST_BUFFER_PTS(b) = GstClockTime(std::llround(f.t * GST_SECOND));
      GST_BUFFER_DURATION(b) = GST_SECOND / 10;
    }
    GstBuffer* out = gst_harness_push_and_pull(h, b);
    EXPECT_NE(out, nullptr);
    if (!out) break;
    run.buffers++;
    for (const PpdEvent& e : meta::events(meta::get<PpdEventMeta>(out)))
      run.metas.push_back({ppd_event_get_event_type_name(&e), e.start_running_time / 1e9, e.end_running_time / 1e9,
                           e.confidence, GST_BUFFER_PTS(out) / 1e9, e.n_actors, e.cause, e.stop_distance});
    gst_buffer_unref(out);
  }
  gst_harness_push_event(h, gst_event_new_eos());
  while (GstEvent* ev = gst_harness_try_pull_event(h)) {
    const GstStructure* s = gst_event_get_structure(ev);
    guint64 id = 0;
    if (GST_EVENT_TYPE(ev) == GST_EVENT_CUSTOM_DOWNSTREAM && gst_structure_has_name(s, "ppd-event") &&
        gst_structure_get_uint64(s, "id", &id))
      run.announced.push_back(id);
    gst_event_unref(ev);
  }
  while (GstMessage* m = gst_bus_pop(bus)) {
    run.warnings += GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING;
    const GstStructure* s = gst_message_get_structure(m);
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && gst_structure_has_name(s, "ppd-event"))
      run.messages.push_back(gst_structure_copy(s));
    gst_message_unref(m);
  }
}

double iou(double a0, double a1, double b0, double b1) {
  const double inter = std::min(a1, b1) - std::max(a0, b0);
  return inter <= 0 ? 0 : inter / (std::max(a1, b1) - std::min(a0, b0));
}

}  // namespace

TEST(PpdEvents, RecognisesASuddenStopWithMetaAndMessage) {
  const ev::ObservedClip clip = ev::observeScenario(scenario("sudden-stop-pedestrian"), 31, ev::NoiseModel(), 10);
  ASSERT_EQ(clip.labels.size(), 1u);
  const ev::LabelledInterval& truth = clip.labels[0];
  Output run;
  feed("ppdevents", clip.frames, run);
  EXPECT_EQ(run.buffers, int(clip.frames.size()));
  ASSERT_EQ(run.metas.size(), 1u);
  const Seen& s = run.metas[0];
  EXPECT_EQ(s.type, "sudden-stop-pedestrian");
  EXPECT_GE(iou(s.start, s.end, truth.start, truth.end), 0.5);
  EXPECT_LE(s.at - s.end, 2.0);  // recognised no later than 2 s after it ends
  EXPECT_EQ(s.cause, PPD_OBJECT_CLASS_PEDESTRIAN);
  EXPECT_GE(s.n_actors, 1u);
  EXPECT_GT(s.stop_distance, 2.0);

  ASSERT_EQ(run.messages.size(), 1u);
  const GstStructure* m = run.messages[0];
  EXPECT_STREQ(gst_structure_get_string(m, "type"), "sudden-stop-pedestrian");
  EXPECT_STREQ(gst_structure_get_string(m, "cause"), "pedestrian");
  double conf = -1, peak = 0;
  guint64 start = 0, stream_start = 0;
  EXPECT_TRUE(gst_structure_get_double(m, "confidence", &conf));
  EXPECT_GE(conf, 0.5);
  EXPECT_LE(conf, 1.0);
  EXPECT_TRUE(gst_structure_get_double(m, "peak-deceleration", &peak));
  EXPECT_GT(peak, 3.92 * 0.8);
  EXPECT_TRUE(gst_structure_get_uint64(m, "start", &start));
  EXPECT_TRUE(gst_structure_get_uint64(m, "stream-start", &stream_start));
  EXPECT_EQ(start, stream_start);  // one segment from 0
  const GValue* actors = gst_structure_get_value(m, "actors");
  ASSERT_NE(actors, nullptr);
  EXPECT_GE(gst_value_array_get_size(actors), 1u);
}

// ppdtrack reports a young track, or one whose boxes the frame cuts, with
// NaN positions (no road position yet). Those frames must not spoil the
// track's later ones: the car that overtakes us is found as when the
// tracker had left those frames out (held-out drive 102 lost its overtaken).
TEST(PpdEvents, ATracksFramesWithoutARoadPositionSpoilNothing) {
  const ev::ObservedClip clip = ev::observeScenario(scenario("overtaken"), 31, ev::NoiseModel(), 10);
  ASSERT_EQ(clip.labels.size(), 1u);
  std::vector<ev::FrameObs> with_nan = clip.frames, without = clip.frames;
  int unplaced = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < clip.frames.size(); i++)
    for (std::size_t k = clip.frames[i].tracks.size(); k-- > 0;) {
      const auto& ids = clip.frames[i].tracks;
      // The first three frames of every track.
      int seen_before = 0;
      for (std::size_t j = 0; j < i; j++)
        for (const ev::TrackObs& o : clip.frames[j].tracks) seen_before += o.id == ids[k].id;
      if (seen_before >= 3) continue;
      ev::TrackObs& o = with_nan[i].tracks[k];
      o.x = o.z = o.vx = o.vz = o.world_x = o.world_z = nan;
      without[i].tracks.erase(without[i].tracks.begin() + std::ptrdiff_t(k));
      unplaced++;
    }
  ASSERT_GT(unplaced, 0);
  Output a, b;
  feed("ppdevents", with_nan, a);
  feed("ppdevents", without, b);
  ASSERT_EQ(b.metas.size(), 1u);
  EXPECT_EQ(b.metas[0].type, "overtaken");
  ASSERT_EQ(a.metas.size(), b.metas.size());
  EXPECT_EQ(a.metas[0].type, b.metas[0].type);
  EXPECT_DOUBLE_EQ(a.metas[0].start, b.metas[0].start);
  EXPECT_DOUBLE_EQ(a.metas[0].end, b.metas[0].end);
  EXPECT_DOUBLE_EQ(a.metas[0].confidence, b.metas[0].confidence);
}

// An event still going on at EOS has no buffer left to carry it: it goes
// downstream as a custom event too (ppdeventclips makes its clip from it).
TEST(PpdEvents, EventsFoundAtEosAreSentDownstream) {
  const ev::ObservedClip clip = ev::observeScenario(scenario("sudden-stop-pedestrian"), 31, ev::NoiseModel(), 10);
  ASSERT_EQ(clip.labels.size(), 1u);
  std::vector<ev::FrameObs> cut;
  for (const ev::FrameObs& f : clip.frames)
    if (f.t <= clip.labels[0].end + 0.2) cut.push_back(f);
  Output run;
  feed("ppdevents", cut, run);
  ASSERT_EQ(run.messages.size(), 1u);
  EXPECT_TRUE(run.metas.empty()) << "the stream ended before the event could be on a buffer";
  guint64 id = 0;
  EXPECT_TRUE(gst_structure_get_uint64(run.messages[0], "id", &id));
  EXPECT_EQ(run.announced, std::vector<guint64>{id});
}

TEST(PpdEvents, NothingInACruise) {
  const ev::ObservedClip clip = ev::observeScenario(scenario("cruise"), 32, ev::NoiseModel(), 10);
  Output run;
  feed("ppdevents", clip.frames, run);
  EXPECT_TRUE(run.metas.empty());
  EXPECT_TRUE(run.messages.empty());
}

// The bundled model with one event only, `event`, whose tree says yes to
// every `anchor` sub-event (its end `end_offset` s after it), saved under
// `file` in the temporary folder; returns its path.
static std::string saveAlwaysYesModel(const char* event, const char* anchor, double end_offset, const char* file) {
  ev::Model m = ev::Model::load(sourceRoot() + "/models/events-default.json");
  m.events.clear();
  ev::EventModel e;
  e.name = event;
  e.anchor = ev::subEventIndex(anchor);
  e.end_offset = end_offset;
  ev::Example yes;
  yes.anchor.type = e.anchor;
  yes.positive = true;
  e.tree = ev::StrTree::batch({yes}, m.tree);
  m.events.push_back(std::move(e));
  const std::string path = tempPath(file);
  m.save(path);
  return path;
}

// The element reports only what satisfies its definition (docs/events.md,
// "Checks at report time"): with a tree that says yes to every braking, a
// stop is reported, clamped to the last frame although the model's offset
// puts its end 3 s later, and steady freeway driving with a 2.85 m/s² dip
// (solidWhiteRight's "sudden stop") is not.
TEST(PpdEvents, ReportsOnlyWhatMeetsItsDefinition) {
  const std::string path = saveAlwaysYesModel("sudden-stop-vehicle", "decelerating", 3.0, "always-yes.json");
  // From `v0` m/s, `accel(t)` m/s², 10 fps, never below standstill.
  auto drive = [](double seconds, double v0, double (*accel)(double)) {
    std::vector<ev::FrameObs> frames;
    double v = v0, z = 0;
    for (int i = 0; i <= int(seconds * 10); i++) {
      ev::FrameObs f;
      f.index = i;
      f.t = i / 10.0;
      f.speed = v;
      f.accel = v > 0 ? accel(f.t) : 0.0;
      f.z = z;
      frames.push_back(f);
      z += v * 0.1;
      v = std::max(0.0, v + accel(f.t) * 0.1);
    }
    return frames;
  };
  const auto stop = drive(5.5, 12, [](double t) { return t >= 3 ? -6.0 : 0.0; });
  Output stopped;
  feed("ppdevents model=" + path, stop, stopped);
  ASSERT_FALSE(stopped.messages.empty());  // at EOS: messages, no buffer metas
  for (const GstStructure* s : stopped.messages) {
    EXPECT_STREQ(gst_structure_get_string(s, "type"), "sudden-stop-vehicle");
    guint64 start = 0, end = 0;
    ASSERT_TRUE(gst_structure_get_uint64(s, "start", &start) && gst_structure_get_uint64(s, "end", &end));
    EXPECT_GT(end, start);
    EXPECT_LE(end, GstClockTime(stop.back().t * GST_SECOND + 0.5));
  }
  const auto dip = drive(10, 22, [](double t) { return t > 3 && t < 5 ? -2.85 : 0.0; });
  Output cruising;
  feed("ppdevents model=" + path, dip, cruising);
  EXPECT_TRUE(cruising.metas.empty());
  EXPECT_TRUE(cruising.messages.empty());
  std::remove(path.c_str());
}

// The element hands ppdtrack's boxes and missed frames to the near-collision
// check (lib/ppd/events/definitions.cpp): a stopped car approached at 8 m/s is
// one; a flat marking on the road at the same ranges, its box foreshortened,
// is not, and neither is the car while the tracker only predicts it.
TEST(PpdEvents, ANearCollisionIsWithAnUprightObjectTheTrackerSees) {
  const std::string path = saveAlwaysYesModel("near-collision", "closing-fast", 0.0, "near-collision-yes.json");
  // 8 m/s towards a car standing 25 m ahead, 2.8 s at 10 fps, its box from
  // a 1000 px focal length: `h_of(z)` pixels tall, 1.8 m across.
  auto approach = [](double (*h_of)(double), bool matched_near) {
    std::vector<ev::FrameObs> frames;
    for (int i = 0; i <= 28; i++) {
      ev::FrameObs f;
      f.index = i;
      f.t = i / 10.0;
      f.speed = 8;
      f.z = 8 * f.t;
      ev::TrackObs o;
      o.id = 1;
      o.z = 25 - f.z;
      o.vz = -8;
      o.world_z = 25;
      o.box_w = 1800 / o.z;
      o.box_h = h_of(o.z);
      o.matched = matched_near || o.z > 19;  // a time to collision above 2.1 s
      f.tracks.push_back(o);
      frames.push_back(f);
    }
    return frames;
  };
  auto count = [&](const std::vector<ev::FrameObs>& frames) {
    Output out;
    feed("ppdevents model=" + path, frames, out);
    return out.messages.size();
  };
  EXPECT_GE(count(approach([](double z) { return 1500 / z; }, true)), 1u);
  EXPECT_EQ(count(approach([](double z) { return 1000 * 1.5 * 2.0 / (z * (z + 2)); }, true)), 0u);
  EXPECT_EQ(count(approach([](double z) { return 1500 / z; }, false)), 0u);
  std::remove(path.c_str());
}

TEST(PpdEvents, WithoutEgoMotionWarnsOnceAndPassesBuffers) {
  std::vector<ev::FrameObs> frames(12);
  for (std::size_t i = 0; i < frames.size(); i++) frames[i].t = i / 10.0;
  Output run;
  feed("ppdevents", frames, run, false);
  EXPECT_EQ(run.buffers, 12);
  EXPECT_EQ(run.warnings, 1);
}

TEST(PpdEvents, CorruptModelIsAnErrorAtStart) {
  const std::string path = tempPath("corrupt.json");
  std::ofstream(path) << "{\"format\": \"ppd-events-model\", \"version\": 1, \"subevents\": [";
  expectPipelineError("fakesrc num-buffers=1 ! ppdevents model=" + path + " ! fakesink",
                      "Cannot load the events model");
  expectPipelineError("fakesrc num-buffers=1 ! ppdevents model=/nonexistent/model.json ! fakesink",
                      "Cannot load the events model");
}

namespace {

// The user's notion of a harsh left turn: lateral acceleration of 3 m/s² or
// more to the left, from the simulated motion.
bool harshTurn(const std::string& file, uint64_t seed, double& start, double& end) {
  sim::Drive drive({sim::Scenario::load(file, seed)});
  drive.setFps(10);
  start = end = -1;
  for (long long n = 0; n < drive.frameCount(); n++) {
    const sim::FrameState& f = drive.frame(n);
    if (f.ego.accel_lat <= -3.0) {
      if (start < 0) start = f.t;
      end = f.t;
    }
  }
  return start >= 0 && end > start;
}

}  // namespace

TEST(PpdEvents, UserTaughtEventWorksEndToEnd) {
  const char* train = std::getenv("PPD_TRAIN");
  ASSERT_NE(train, nullptr) << "PPD_TRAIN (the ppd-train tool) is not set";
  const std::string labels = tempPath("labels.json");
  const std::string model = labels.substr(0, labels.rfind('/')) + "/taught.json";
  const std::string bundled = sourceRoot() + "/models/events-default.json";
  {
    std::ofstream out(labels);
    out << "[";
    for (int seed = 1; seed <= 5; seed++) {
      double s, e;
      ASSERT_TRUE(harshTurn(scenario("turn-left"), uint64_t(seed), s, e));
      out << (seed > 1 ? ",\n" : "\n") << "{\"scenario\": \"turn-left\", \"seed\": " << seed
          << ", \"event\": \"harsh-left-turn\", \"start\": " << s << ", \"end\": " << e << "}";
    }
    out << "]\n";
  }
  const std::string cmd = std::string(train) + " --model " + bundled + " --output " + model + " " + labels;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  // The other events are untouched: their trees, and so their F1, are the same.
  const ev::Model before = ev::Model::load(bundled), after = ev::Model::load(model);
  ASSERT_EQ(after.events.size(), before.events.size() + 1);
  for (const ev::EventModel& e : before.events) {
    const ev::EventModel* a = after.find(e.name);
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(a->tree.toJson(), e.tree.toJson()) << e.name;
  }

  // Found in unseen turns, and not in drives without one.
  for (uint64_t seed : {41, 42, 43}) {
    double s, e;
    ASSERT_TRUE(harshTurn(scenario("turn-left"), seed, s, e));
    Output run;
    feed("ppdevents model=" + model, ev::observeScenario(scenario("turn-left"), seed, ev::NoiseModel(), 10).frames, run);
    int found = 0;
    for (const Seen& m : run.metas) found += m.type == "harsh-left-turn" && iou(m.start, m.end, s, e) >= 0.5;
    EXPECT_EQ(found, 1) << "turn-left seed " << seed;
  }
  for (const char* other : {"cruise", "overtake", "normal-stop"}) {
    Output run;
    feed("ppdevents model=" + model, ev::observeScenario(scenario(other), 44, ev::NoiseModel(), 10).frames, run);
    for (const Seen& m : run.metas) EXPECT_NE(m.type, "harsh-left-turn") << other;
  }
}

TEST(PpdEvents, BundledModelIsWhatTheLibraryTrainingWrites) {
  const char* train = std::getenv("PPD_TRAIN");
  ASSERT_NE(train, nullptr) << "PPD_TRAIN (the ppd-train tool) is not set";
  const std::string out = tempPath("library.json");
  // scripts/train-events-model.sh: the library, then the chain recordings.
  const std::string cmd = std::string(train) + " --library " + sourceRoot() + "/scenarios --seed 1 --output " + out +
                          " >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string chain = std::string(train) + " --model " + out + " --output " + out + " " + sourceRoot() +
                            "/models/chain/labels.json >/dev/null";
  ASSERT_EQ(std::system(chain.c_str()), 0) << chain;
  EXPECT_EQ(ev::Model::load(out).toJson(), ev::Model::load(sourceRoot() + "/models/events-default.json").toJson())
      << "models/events-default.json is stale: run scripts/train-events-model.sh";
}

TEST(PpdEvents, RecordedDriveScoresAgainstItsGroundTruth) {
  // A rendered drive through the odometry and the recogniser, recorded by
  // ppdmetadump: what ppd-eval-events --score reads back, the drive's labels
  // and the events' final updates, must match one to one.
  const std::string truth = tempPath("drive.json"), records = tempPath("metas.jsonl");
  GstElement* p = parseLaunch(
      "ppdsimsrc scenario=sudden-acceleration seed=33 ground-truth=" + truth +
      " ! video/x-raw,format=I420,width=640,height=360 ! ppdodometry fx=554.256 fy=554.256 camera-height=1.4"
      " ! ppdevents ! ppdmetadump location=" + records + " ! fakesink");
  ASSERT_NE(p, nullptr);
  PipelineResult r = runToEos(p, 300);
  gst_object_unref(p);
  ASSERT_TRUE(r.eos) << r.error;
  const std::vector<ev::LabelledInterval> labels = ev::readGroundTruthEvents(truth);
  const std::vector<ev::Detection> found = ev::readRecordedEvents(records);
  ASSERT_EQ(labels.size(), 1u);
  EXPECT_EQ(labels[0].event, "sudden-acceleration");
  std::vector<ev::Detection> same;
  for (const ev::Detection& d : found) {
    EXPECT_GE(d.end, d.start);
    EXPECT_LE(d.end, 14.1);  // stream seconds of a 14 s scenario
    if (d.event == labels[0].event) same.push_back(d);
  }
  const ev::Counts c = ev::match(same, labels, ev::Overlap::IoU);
  EXPECT_EQ(c.tp, 1) << found.size() << " events recorded";
  EXPECT_EQ(c.fp, 0);
  // What ppd-eval-events --replay recognises again in the recorded metas is
  // what the element reported (REPLAY=1 tools/eval-events-heldout.sh rests
  // on it); times within a frame (the replay multiplies nanoseconds by 1e-9,
  // the element divides, and a window's edge can move by one frame).
  ev::Recogniser replay(ev::Model::load(sourceRoot() + "/models/events-default.json"));
  std::vector<ev::Detection> again;
  for (const ev::FrameObs& f : ev::readTrajectories(records))
    for (ev::Detection& d : replay.push(f)) again.push_back(std::move(d));
  for (ev::Detection& d : replay.finish()) again.push_back(std::move(d));
  again = ev::latestReports(std::move(again));
  ASSERT_EQ(again.size(), found.size());
  for (std::size_t i = 0; i < found.size(); i++) {
    EXPECT_EQ(again[i].event, found[i].event) << i;
    EXPECT_NEAR(again[i].start, found[i].start, 0.034) << i;
    EXPECT_NEAR(again[i].end, found[i].end, 0.034) << i;
    EXPECT_NEAR(again[i].confidence, found[i].confidence, 1e-6) << i;
  }
  EXPECT_THROW(ev::readRecordedEvents(truth + ".absent"), std::runtime_error);

  // The recording and its ground truth teach the model: every labelled event
  // gets its examples from the drive, the others stay as they were.
  const char* train = std::getenv("PPD_TRAIN");
  ASSERT_NE(train, nullptr) << "PPD_TRAIN (the ppd-train tool) is not set";
  const std::string list = tempPath("chain-labels.json"), taught = tempPath("chain-model.json");
  std::ofstream(list) << "[{\"trajectories\": \"" << records << "\", \"ground-truth\": \"" << truth << "\"}]\n";
  const std::string bundled = sourceRoot() + "/models/events-default.json";
  const std::string cmd = std::string(train) + " --model " + bundled + " --output " + taught + " " + list;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const ev::Model before = ev::Model::load(bundled), after = ev::Model::load(taught);
  for (const ev::EventModel& e : before.events) {
    const ev::EventModel* a = after.find(e.name);
    ASSERT_NE(a, nullptr) << e.name;
    if (e.name == "sudden-acceleration") EXPECT_GT(a->tree.examples().size(), e.tree.examples().size());
    else EXPECT_EQ(a->tree.toJson(), e.tree.toJson()) << e.name;
  }
  // A ground truth without trajectories is refused.
  std::ofstream(list) << "[{\"ground-truth\": \"" << truth << "\"}]\n";
  EXPECT_NE(std::system((cmd + " 2>/dev/null").c_str()), 0);
}
