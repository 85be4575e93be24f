// ppdsrc over a real RTSP camera (tests/tools/rtsp_server.py) that goes
// away and comes back: the source is rebuilt until video flows again, the
// stream downstream goes on in running time after a ppd-gap event, the
// element gives up after max-retries, EOS ends a stream in an outage, and a
// file plays once to its end. Rebuilds come every few milliseconds here, so
// that a race between a rebuild and the pipeline's own state changes shows
// (it did: a source started again between its NULL and its removal, a
// GStreamer-CRITICAL, fatal under the suite's G_DEBUG).
#include "child_process.hpp"
#include "test_encoding.hpp"
#include "video_suite.hpp"

#include <ppd/ppdgap.h>

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <mutex>
#include <string>

namespace fs = std::filesystem;
using namespace ppd::test;

namespace {

// What reaches the sink, seen from its pad's streaming thread.
struct SinkLog {
  std::mutex m;
  GstSegment segment;
  int buffers = 0;
  int gaps = 0;
  int buffers_after_gap = 0;
  GstClockTime last_rt = GST_CLOCK_TIME_NONE;
  GstClockTime rt_before_gap = GST_CLOCK_TIME_NONE;
  int backwards = 0;  // buffers whose running time went back
};

GstPadProbeReturn onSinkData(GstPad*, GstPadProbeInfo* info, gpointer data) {
  SinkLog& log = *static_cast<SinkLog*>(data);
  std::lock_guard<std::mutex> lock(log.m);
  if (GST_PAD_PROBE_INFO_TYPE(info) & GST_PAD_PROBE_TYPE_BUFFER) {
    GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
    const GstClockTime rt = log.segment.format == GST_FORMAT_TIME
                                ? gst_segment_to_running_time(&log.segment, GST_FORMAT_TIME, GST_BUFFER_PTS(b))
                                : GST_CLOCK_TIME_NONE;
    if (GST_CLOCK_TIME_IS_VALID(rt)) {
      if (GST_CLOCK_TIME_IS_VALID(log.last_rt) && rt < log.last_rt) log.backwards++;
      log.last_rt = rt;
    }
    log.buffers++;
    if (log.gaps > 0) log.buffers_after_gap++;
  } else {
    GstEvent* e = GST_PAD_PROBE_INFO_EVENT(info);
    if (GST_EVENT_TYPE(e) == GST_EVENT_SEGMENT) {
      gst_event_copy_segment(e, &log.segment);
    } else if (ppd_gap_event_parse(e, nullptr, nullptr, nullptr)) {
      if (log.gaps == 0) log.rt_before_gap = log.last_rt;
      log.gaps++;
    }
  }
  return GST_PAD_PROBE_OK;
}

// A pipeline `ppdsrc ! fakesink` and what its bus said.
class Recording {
 public:
  explicit Recording(const std::string& src_props) {
    GError* err = nullptr;
    pipeline_ = gst_parse_launch(("ppdsrc name=src " + src_props + " ! fakesink name=sink sync=false").c_str(), &err);
    if (err) {
      parse_error_ = err->message;
      g_error_free(err);
    }
    if (!pipeline_) return;
    gst_segment_init(&sink_.segment, GST_FORMAT_UNDEFINED);
    src_ = gst_bin_get_by_name(GST_BIN(pipeline_), "src");
    GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline_), "sink");
    GstPad* pad = gst_element_get_static_pad(sink, "sink");
    gst_pad_add_probe(pad, GstPadProbeType(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM),
                      onSinkData, &sink_, nullptr);
    gst_object_unref(pad);
    gst_object_unref(sink);
    bus_ = gst_element_get_bus(pipeline_);
  }
  ~Recording() {
    if (!pipeline_) return;
    gst_element_set_state(pipeline_, GST_STATE_NULL);
    gst_object_unref(bus_);
    gst_object_unref(src_);
    gst_object_unref(pipeline_);
  }
  bool ok() const { return pipeline_ != nullptr; }
  const std::string& parseError() const { return parse_error_; }
  GstElement* pipeline() { return pipeline_; }
  GstElement* src() { return src_; }

  // Reads the bus for up to `timeout_s`, or until `done()` holds.
  template <typename Done>
  bool pumpUntil(double timeout_s, Done done) {
    const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s * G_USEC_PER_SEC);
    while (!done()) {
      if (g_get_monotonic_time() >= deadline) return false;
      GstMessage* msg = gst_bus_timed_pop(bus_, 20 * GST_MSECOND);
      if (msg) handle(msg);
    }
    return true;
  }
  void pumpFor(double seconds) {
    pumpUntil(seconds, [] { return false; });
  }

  int buffers() {
    std::lock_guard<std::mutex> lock(sink_.m);
    return sink_.buffers;
  }
  SinkLog& sink() { return sink_; }

  int sources_lost = 0;
  int gap_messages = 0;
  bool eos = false;
  std::string error;  // the first ERROR's text

 private:
  void handle(GstMessage* msg) {
    switch (GST_MESSAGE_TYPE(msg)) {
      case GST_MESSAGE_ERROR:
        if (error.empty()) {
          GError* e = nullptr;
          gst_message_parse_error(msg, &e, nullptr);
          error = e ? e->message : "?";
          g_clear_error(&e);
        }
        break;
      case GST_MESSAGE_EOS:
        eos = true;
        break;
      case GST_MESSAGE_ELEMENT: {
        const GstStructure* s = gst_message_get_structure(msg);
        if (gst_structure_has_name(s, "ppd-source-lost")) sources_lost++;
        if (gst_structure_has_name(s, PPD_GAP_EVENT_NAME)) gap_messages++;
        break;
      }
      case GST_MESSAGE_CLOCK_LOST:
        // What an application does (gst-launch-1.0, ppd-record).
        gst_element_set_state(pipeline_, GST_STATE_PAUSED);
        gst_element_set_state(pipeline_, GST_STATE_PLAYING);
        break;
      default:
        break;
    }
    gst_message_unref(msg);
  }

  GstElement* pipeline_ = nullptr;
  GstElement* src_ = nullptr;
  GstBus* bus_ = nullptr;
  SinkLog sink_;
  std::string parse_error_;
};

// 30 s of a test pattern at 15 fps, VP8 in WebM with a keyframe a second:
// a camera's stream, small.
class PpdSrc : public VideoSuite<PpdSrc> {
 public:
  static SuiteVideo video() {
    return {"ppd-test-src", "camera.webm",
            "videotestsrc num-buffers=450 ! video/x-raw,width=160,height=120,framerate=15/1 ! " +
                std::string(kVp8Encoder) + " keyframe-max-dist=15 ! webmmux",
            120};
  }

 protected:
  void SetUp() override {
    GstElementFactory* f = gst_element_factory_find("ppdsrc");
    ASSERT_NE(f, nullptr) << "ppdsrc not found (GST_PLUGIN_PATH)";
    gst_object_unref(f);
    VideoSuite::SetUp();
  }

};

// Generous: the build may be instrumented, the machine a loaded 2-core one.
constexpr double kFirstVideoS = 60;

// The tests with a camera: the RTSP server serving the video, stopped at the
// end; `url_` is where.
class PpdSrcCamera : public PpdSrc {
 protected:
  void SetUp() override {
    PpdSrc::SetUp();
    if (HasFatalFailure()) return;
    if (!haveRtspServer()) GTEST_SKIP() << "no gst-rtsp-server for Python (Debian: gir1.2-gst-rtsp-server-1.0)";
    port_ = freePort();
    ASSERT_GT(port_, 0) << "no free port";
    ASSERT_TRUE(startCamera());
    url_ = "rtsp://127.0.0.1:" + std::to_string(port_) + "/drive";
  }
  void TearDown() override {
    if (server_.pid > 0) {
      kill(server_.pid, SIGTERM);
      waitChild(server_, 10);
    }
  }

  // The server (again, on the same port), listening.
  ::testing::AssertionResult startCamera() {
    server_ = startRtspServer(port_, video_, dir_ / ("server-" + std::to_string(starts_++) + ".log"));
    if (!waitForLine(server_, "ready", 60))
      return ::testing::AssertionFailure() << "the RTSP server did not start:\n" << readFile(server_.log);
    return ::testing::AssertionSuccess();
  }
  void killCamera() {
    kill(server_.pid, SIGKILL);  // gone, without a goodbye
    waitChild(server_, 10);
  }
  // `rec` playing, with `frames` frames from the camera through.
  ::testing::AssertionResult playFirstFrames(Recording& rec, int frames) {
    if (!rec.ok()) return ::testing::AssertionFailure() << rec.parseError();
    if (gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
      return ::testing::AssertionFailure() << "cannot start: " << rec.error;
    if (!rec.pumpUntil(kFirstVideoS, [&] { return rec.buffers() >= frames || !rec.error.empty(); }))
      return ::testing::AssertionFailure() << "no video from the camera";
    if (!rec.error.empty()) return ::testing::AssertionFailure() << rec.error;
    return ::testing::AssertionSuccess();
  }

  int port_ = 0, starts_ = 0;
  std::string url_;
  Child server_;
};

TEST_F(PpdSrcCamera, ACameraThatGoesAwayIsRebuiltUntilItIsBackAndTheStreamGoesOn) {
  // Attempts every 10-20 ms: hundreds of rebuilds while the camera is away.
  Recording rec("uri=" + url_ + " timeout=1 retry-delay=0.01 max-retry-delay=0.02");
  ASSERT_TRUE(playFirstFrames(rec, 15));

  killCamera();
  // Away for a while, with an application pausing and resuming the pipeline
  // in the middle of it (as one does on CLOCK_LOST).
  rec.pumpFor(4);
  gst_element_set_state(rec.pipeline(), GST_STATE_PAUSED);
  gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING);
  rec.pumpFor(4);
  EXPECT_EQ(rec.error, "") << "an outage is not an error while retries are left";
  EXPECT_GE(rec.sources_lost, 20) << "the source was not rebuilt over and over";
  guint reconnections = 99;
  g_object_get(rec.src(), "reconnections", &reconnections, nullptr);
  EXPECT_EQ(reconnections, 0u);
  const int before = rec.buffers();

  ASSERT_TRUE(startCamera());
  ASSERT_TRUE(rec.pumpUntil(kFirstVideoS, [&] {
    std::lock_guard<std::mutex> lock(rec.sink().m);
    return rec.sink().buffers_after_gap >= 15 || !rec.error.empty();
  })) << "no video after the camera came back (" << rec.buffers() - before << " buffers)";
  EXPECT_EQ(rec.error, "");
  g_object_get(rec.src(), "reconnections", &reconnections, nullptr);
  EXPECT_EQ(reconnections, 1u);
  EXPECT_EQ(rec.gap_messages, 1);
  std::lock_guard<std::mutex> lock(rec.sink().m);
  EXPECT_EQ(rec.sink().gaps, 1) << "downstream heard of the gap once";
  EXPECT_EQ(rec.sink().backwards, 0) << "running time went back across the gap";
  // The new session starts its stream again from 0: the running time after
  // the gap is after the last one before it, by about the outage.
  ASSERT_TRUE(GST_CLOCK_TIME_IS_VALID(rec.sink().rt_before_gap));
  EXPECT_GT(rec.sink().last_rt, rec.sink().rt_before_gap + 8 * GST_SECOND);
}

// A rebuilt source is out of the bin's state changes, and GstBin answers for
// it with its last return: NO_PREROLL, a live source's going to PAUSED. Given
// back for PAUSED to PLAYING it made the pipeline stop waiting for its sink,
// which a pause had sent to preroll: the sink took one frame and held it for
// ever (CI, under load, when a pause found a rebuilt source). A pause longer
// than `timeout` is no lost camera either.
TEST_F(PpdSrcCamera, APausedPipelineGoesOnAfterAReconnection) {
  Recording rec("uri=" + url_ + " timeout=1 retry-delay=0.05");
  ASSERT_TRUE(playFirstFrames(rec, 15));
  killCamera();
  ASSERT_TRUE(rec.pumpUntil(30, [&] { return rec.sources_lost >= 1; }));
  ASSERT_TRUE(startCamera());
  ASSERT_TRUE(rec.pumpUntil(kFirstVideoS, [&] {
    std::lock_guard<std::mutex> lock(rec.sink().m);
    return rec.sink().buffers_after_gap >= 15 || !rec.error.empty();
  })) << "no video after the camera came back";
  const int lost = rec.sources_lost;

  for (int pause = 0; pause < 2; ++pause) {
    ASSERT_NE(gst_element_set_state(rec.pipeline(), GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
    rec.pumpFor(2);  // twice `timeout`
    ASSERT_NE(gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
    const int before = rec.buffers();
    EXPECT_TRUE(rec.pumpUntil(kFirstVideoS, [&] { return rec.buffers() >= before + 30 || !rec.error.empty(); }))
        << "pause " << pause + 1 << ": " << rec.buffers() - before << " buffers after it";
    EXPECT_EQ(rec.error, "");
  }
  EXPECT_EQ(rec.sources_lost, lost) << "a pause was taken for a lost camera";
  guint reconnections = 0;
  g_object_get(rec.src(), "reconnections", &reconnections, nullptr);
  EXPECT_EQ(reconnections, 1u);
}

TEST_F(PpdSrcCamera, GivesUpWithAnErrorAfterMaxRetries) {
  Recording rec("uri=" + url_ + " timeout=1 retry-delay=0.05 max-retries=3");
  ASSERT_TRUE(playFirstFrames(rec, 5));
  killCamera();
  ASSERT_TRUE(rec.pumpUntil(30, [&] { return !rec.error.empty(); })) << "no error after 3 failed attempts";
  EXPECT_NE(rec.error.find("after 3 attempts"), std::string::npos) << rec.error;
  EXPECT_EQ(rec.sources_lost, 4) << "the loss and three failed attempts";
}

TEST_F(PpdSrcCamera, EosDuringAnOutageEndsTheStream) {
  Recording rec("uri=" + url_ + " timeout=1 retry-delay=0.2");
  ASSERT_TRUE(playFirstFrames(rec, 5));
  killCamera();
  ASSERT_TRUE(rec.pumpUntil(30, [&] { return rec.sources_lost >= 2; }));
  // The user stops the recording while the camera is away: the stream ends
  // (a sink finishes its file) instead of waiting for a camera.
  gst_element_send_event(rec.pipeline(), gst_event_new_eos());
  EXPECT_TRUE(rec.pumpUntil(10, [&] { return rec.eos; })) << "no EOS in an outage";
  EXPECT_EQ(rec.error, "");
}

TEST_F(PpdSrc, AFileIsPlayedOnceToItsEnd) {
  gchar* uri = gst_filename_to_uri(video_.c_str(), nullptr);
  Recording rec(std::string("uri=") + uri);
  g_free(uri);
  ASSERT_TRUE(rec.ok()) << rec.parseError();
  ASSERT_NE(gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  ASSERT_TRUE(rec.pumpUntil(120, [&] { return rec.eos || !rec.error.empty(); }));
  EXPECT_EQ(rec.error, "");
  EXPECT_EQ(rec.buffers(), 450);
  EXPECT_EQ(rec.sources_lost, 0) << "the end of a file is not a lost camera";
}

TEST_F(PpdSrc, AMissingFileAndNoUriAreErrors) {
  {
    Recording rec("uri=file:///nonexistent/ppd/camera.webm");
    ASSERT_TRUE(rec.ok()) << rec.parseError();
    gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING);
    ASSERT_TRUE(rec.pumpUntil(30, [&] { return !rec.error.empty() || rec.eos; }));
    EXPECT_NE(rec.error, "");
    EXPECT_EQ(rec.sources_lost, 0) << "a file that is not there is not retried";
  }
  {
    Recording rec("");
    ASSERT_TRUE(rec.ok()) << rec.parseError();
    EXPECT_EQ(gst_element_set_state(rec.pipeline(), GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
    ASSERT_TRUE(rec.pumpUntil(5, [&] { return !rec.error.empty(); }));
    EXPECT_NE(rec.error.find("URI"), std::string::npos) << rec.error;
  }
}

}  // namespace
