// ppd-record as a user runs it (PPD_RECORD): a child process recording a
// simulated drive file at its own pace (--realtime), interrupted by SIGINT
// mid-drive, must leave a valid diary with the drive and its trajectory and
// playable clips, and exit 0; a missing source and one that is not video
// must exit 1 with a message that says so.
#include "child_process.hpp"
#include "record_suite.hpp"
#include "test_encoding.hpp"
#include "ppd/diary/diary.hpp"
#include "ppd/json.hpp"
#include "test_paths.hpp"

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace diary = ppd::diary;
using namespace ppd::test;

namespace {

// Generous: the machine may be a loaded 2-core one, the build instrumented.
constexpr int kStartTimeoutS = 240;
constexpr int kStopTimeoutS = 120;

// A buffer probe on the sink pad of the element named `at`.
struct Probe {
  const char* at = nullptr;
  GstPadProbeCallback callback = nullptr;
  gpointer data = nullptr;
};

// Runs a launch line to EOS in this process, with `probe` on; "" or the error.
std::string runWithProbe(const std::string& line, const Probe& probe) {
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(line.c_str(), &err);
  if (!pipeline) {
    std::string m = err ? err->message : "parse failed";
    g_clear_error(&err);
    return m;
  }
  g_clear_error(&err);  // a warning-level error (missing property) still gives a pipeline
  if (probe.at) {
    GstElement* e = gst_bin_get_by_name(GST_BIN(pipeline), probe.at);
    GstPad* pad = gst_element_get_static_pad(e, "sink");
    gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, probe.callback, probe.data, nullptr);
    gst_object_unref(pad);
    gst_object_unref(e);
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(bus, 300 * GST_SECOND,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  std::string result;
  if (!msg) {
    result = "no EOS within 300 s";
  } else if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gst_message_parse_error(msg, &e, nullptr);
    result = e->message;
    g_error_free(e);
  }
  if (msg) gst_message_unref(msg);
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  return result;
}

// Runs a launch line to EOS; the buffers into `count_at` into `*frames`.
std::string runToEos(const std::string& line, guint64* frames = nullptr, const char* count_at = nullptr) {
  guint64 count = 0;
  Probe probe;
  if (count_at)
    probe = {count_at,
             [](GstPad*, GstPadProbeInfo*, gpointer data) {
               (*static_cast<guint64*>(data))++;
               return GST_PAD_PROBE_OK;
             },
             &count};
  const std::string result = runWithProbe(line, probe);
  if (frames) *frames = count;
  return result;
}

// One simulated drive for the suite: 14 s of the sudden-acceleration
// scenario at 640x360, VP8 in WebM, as a dashcam file would be.
class PpdRecord : public RecordSuite<PpdRecord> {
 public:
  static SuiteVideo video() {
    return {"ppd-test-record", "drive.webm",
            "ppdsimsrc scenario=sudden-acceleration seed=2 ! video/x-raw,width=640,height=360,framerate=30/1 "
            "! videoconvert ! " + std::string(kVp8Encoder) + " ! webmmux",
            300};
  }
};

TEST_F(PpdRecord, SigintMidDriveLeavesAValidDiaryAndPlayableClips) {
  const fs::path out = testFolder("sigint");
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--camera-height", "1.4",
                         "--detector", "hog", "--realtime", video_.string()},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);

  // Poll the diary read-only until it holds a drive with trajectory and an
  // event (its clip is then open, in its post-roll), or, should no event
  // come, 8 s of trajectory; the file lasts 14 s.
  bool ready = false, event_seen = false;
  int code = 0;
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  while (!ready && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ppd-record ended (status " << code << ") before it was interrupted:\n"
                                   << readFile(c.log);
    g_usleep(200000);
    try {
      diary::Diary reader(db.string(), diary::Diary::Mode::ReadOnly);
      for (const diary::Drive& dr : reader.drives()) {
        const auto t = reader.trajectory(dr.id);
        event_seen = !reader.events().empty();
        ready = !t.empty() && (event_seen || t.back().t > 8.0);
      }
    } catch (const diary::DiaryError&) {
      // Not created yet, or the schema is being written.
    }
  }
  if (!ready) {
    kill(c.pid, SIGKILL);
    waitChild(c, 10);
    FAIL() << "no trajectory in the diary within " << kStartTimeoutS << " s:\n" << readFile(c.log);
  }

  ASSERT_EQ(kill(c.pid, SIGINT), 0);
  const gint64 t0 = g_get_monotonic_time();
  code = waitChild(c, kStopTimeoutS);
  const double stop_s = double(g_get_monotonic_time() - t0) / G_USEC_PER_SEC;
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  std::printf("[ stopped ] %.2f s from SIGINT to exit; event before SIGINT: %s\n", stop_s, event_seen ? "yes" : "no");
  EXPECT_NE(log.find("stopping"), std::string::npos) << log;
  EXPECT_NE(log.find("frames "), std::string::npos) << "no progress line:\n" << log;
  EXPECT_NE(log.find("recorded "), std::string::npos) << "no summary:\n" << log;

  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  const auto drives = d.drives();
  ASSERT_EQ(drives.size(), 1u);
  const auto traj = d.trajectory(drives[0].id);
  ASSERT_FALSE(traj.empty());
  EXPECT_GT(drives[0].totals.duration, 0.0);
  EXPECT_NE(drives[0].info.source_uri.find("drive.webm"), std::string::npos) << drives[0].info.source_uri;

  // Every clip the diary names is on disk, whole, and decodes to EOS.
  int clips = 0;
  for (const diary::Event& e : d.events()) {
    for (const diary::Clip& clip : e.clips) {
      const fs::path p = fs::path(clip.path).is_absolute() ? fs::path(clip.path) : out / clip.path;
      ASSERT_TRUE(fs::exists(p)) << p;
      guint64 frames = 0;
      EXPECT_EQ(runToEos("filesrc location=" + p.string() + " ! matroskademux ! vp8dec ! fakesink name=out", &frames,
                         "out"),
                "")
          << p;
      EXPECT_GT(frames, 0u) << p;
      clips++;
    }
  }
  if (event_seen) {
    EXPECT_GT(clips, 0) << "an event was stored before SIGINT but it has no clip";
  }
  for (const auto& f : fs::directory_iterator(out / "clips"))
    EXPECT_NE(f.path().extension(), ".part") << "an unfinished clip was left: " << f.path();
  std::printf("[ diary   ] %zu trajectory samples to %.2f s, %zu events, %d clips\n", traj.size(), traj.back().t,
              d.events().size(), clips);
}

// A second Ctrl-C is the user who will not wait: out at once, status 130,
// and the diary still as the last commit left it.
TEST_F(PpdRecord, ASecondSigintAbortsAtOnce) {
  const fs::path out = testFolder("abort");
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--detector", "hog",
                         "--realtime", video_.string()},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);
  // Until the first progress line: the pipeline is running.
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  int code = 0;
  while (readFile(c.log).find("frames ") == std::string::npos && g_get_monotonic_time() < deadline) {
    ASSERT_FALSE(exited(c, &code)) << "ended (status " << code << "):\n" << readFile(c.log);
    g_usleep(100000);
  }
  ASSERT_EQ(kill(c.pid, SIGINT), 0);
  // The first one is being handled once it says so.
  while (readFile(c.log).find("stopping") == std::string::npos && g_get_monotonic_time() < deadline) {
    if (exited(c, &code)) break;
    g_usleep(5000);
  }
  if (c.pid > 0) {
    kill(c.pid, SIGINT);
    code = waitChild(c, 60);
  }
  // 0 when the first one had already finished the drive (a fast machine).
  std::printf("[ status  ] %d after the second SIGINT\n", code);
  EXPECT_TRUE(code == 130 || code == 0) << code << "\n" << readFile(c.log);
  if (code == 130) {
    EXPECT_NE(readFile(c.log).find("aborted"), std::string::npos) << readFile(c.log);
  }
  if (fs::exists(db)) {
    diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
    EXPECT_EQ(d.check(), "ok");
  }
}

// Until the diary `db` that `c` records holds `samples` trajectory samples
// (read as a viewer would): "", or why not.
std::string waitForTrajectory(Child& c, const fs::path& db, std::size_t samples) {
  const gint64 deadline = g_get_monotonic_time() + kStartTimeoutS * G_USEC_PER_SEC;
  int code = 0;
  while (g_get_monotonic_time() < deadline) {
    if (exited(c, &code)) return "ppd-record ended (status " + std::to_string(code) + "):\n" + readFile(c.log);
    g_usleep(200000);
    try {
      diary::Diary reader(db.string(), diary::Diary::Mode::ReadOnly);
      for (const diary::Drive& dr : reader.drives())
        if (reader.trajectory(dr.id).size() >= samples) return "";
    } catch (const diary::DiaryError&) {
      // Not created yet, or the schema is being written.
    }
  }
  return "no trajectory within " + std::to_string(kStartTimeoutS) + " s:\n" + readFile(c.log);
}

// The RTSP path (rtsp.sh's): the drive served live by gst-rtsp-server on
// 127.0.0.1, recorded, then SIGINT: exit 0, the drive with an rtsp:// URI.
TEST_F(PpdRecord, AnRtspStreamIsRecordedUntilSigint) {
  if (!haveRtspServer()) GTEST_SKIP() << "no gst-rtsp-server for Python (Debian: gir1.2-gst-rtsp-server-1.0)";
  const fs::path out = testFolder("rtsp");
  const int port = freePort();
  ASSERT_GT(port, 0);

  Child server = startRtspServer(port, video_, out / "server.log");
  ASSERT_GT(server.pid, 0);
  StopOnExit stop_server{server};
  int code = 0;
  ASSERT_TRUE(waitForLine(server, "ready", 60)) << readFile(server.log);

  const std::string url = "rtsp://127.0.0.1:" + std::to_string(port) + "/drive";
  const fs::path db = out / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--detector", "hog", url},
                        out / "record.log");
  ASSERT_GT(c.pid, 0);
  ASSERT_EQ(waitForTrajectory(c, db, 4), "");
  kill(c.pid, SIGINT);
  code = waitChild(c, kStopTimeoutS);
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  // Live: the progress line carries drops and latency.
  EXPECT_NE(log.find("latency "), std::string::npos) << log;
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  EXPECT_EQ(d.drives()[0].info.source_uri, url);
  EXPECT_FALSE(d.trajectory(d.drives()[0].id).empty());
}

// `in` (VP8 in WebM) from its first keyframe at or after `from_s` on, with
// timestamps from 0: what a camera that comes back at that point of the
// drive sends. The first kept frame's time in `in` into `*start_s`.
std::string trimVideo(const fs::path& in, const fs::path& out, double from_s, double* start_s) {
  struct Cut {
    GstClockTime from, start = GST_CLOCK_TIME_NONE;
  } cut{GstClockTime(from_s * GST_SECOND)};
  std::string result = runWithProbe(
      "filesrc location=" + in.string() + " ! matroskademux ! identity name=cut ! webmmux ! filesink location=" +
          out.string(),
      {"cut",
       [](GstPad*, GstPadProbeInfo* info, gpointer data) {
         Cut& c = *static_cast<Cut*>(data);
         GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
         if (!GST_CLOCK_TIME_IS_VALID(c.start)) {
           if (GST_BUFFER_PTS(b) < c.from || GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_DELTA_UNIT))
             return GST_PAD_PROBE_DROP;
           c.start = GST_BUFFER_PTS(b);
         }
         b = gst_buffer_make_writable(b);
         GST_BUFFER_PTS(b) -= c.start;
         if (GST_BUFFER_DTS_IS_VALID(b))
           GST_BUFFER_DTS(b) = GST_BUFFER_DTS(b) >= c.start ? GST_BUFFER_DTS(b) - c.start : 0;
         GST_PAD_PROBE_INFO_DATA(info) = b;
         return GST_PAD_PROBE_OK;
       },
       &cut});
  if (result.empty() && !GST_CLOCK_TIME_IS_VALID(cut.start)) result = "no keyframe after " + std::to_string(from_s);
  if (start_s) *start_s = double(cut.start) / GST_SECOND;
  return result;
}

// Issue 9's acceptance: the RTSP server goes away for 10 s twice mid-drive
// and comes back where the drive is by then. ppd-record (through ppdsrc)
// reconnects within 5 s of each return, the diary has both gaps and every
// event of the served drive outside them, in one drive.
TEST_F(PpdRecord, AnRtspCameraThatGoesAwayTwiceIsReconnected) {
  if (!haveRtspServer()) GTEST_SKIP() << "no gst-rtsp-server for Python (Debian: gir1.2-gst-rtsp-server-1.0)";
  const fs::path out = testFolder("reconnect");
  // 83 s with events only of the ego's own motion, which HOG-only chains
  // recognise reliably: sudden-acceleration 3.6-7.1 s, long-stopping
  // 25.0-44.4 s, sudden-acceleration 70.9-75.1 s. 15 fps, a keyframe a
  // second (a camera that comes back starts with one).
  const fs::path video = out / "drive.webm", gt = out / "drive.json";
  ASSERT_EQ(runToEos("ppdsimsrc scenario=sudden-acceleration,long-stopping,sudden-acceleration seed=2 "
                     "ground-truth=" + gt.string() + " ! video/x-raw,width=640,height=360,framerate=15/1 "
                     "! videoconvert ! " + std::string(kVp8Encoder) + " keyframe-max-dist=15 ! webmmux "
                     "! filesink location=" + video.string()),
            "");
  const ppd::Json truth = ppd::Json::parse(readFile(gt));
  const double duration = double(truth.find("frames")->asArray().size()) / 15.0;
  struct TruthEvent {
    std::string type;
    double start, end;
  };
  std::vector<TruthEvent> truth_events;
  for (const ppd::Json& e : truth.find("events")->asArray())
    truth_events.push_back({e.find("type")->asString(), e.find("start")->asNumber(), e.find("end")->asNumber()});
  ASSERT_FALSE(truth_events.empty());

  // The drive positions where the camera goes away, and 10 s later where it
  // comes back: ending 6 s before the long stop, and between it and the
  // last event (recognised 12 s after the return). The first used to be in
  // the long stop: the chain missed it in 2 of 3 runs when the gap ended
  // before it, until one keyframe's step at a standstill stopped breaking
  // the stop in two (MotionFilter, docs/pipelines.md).
  const double lost_at[2] = {8.5, 49.0};
  const int port = freePort();
  ASSERT_GT(port, 0);
  Child server = startRtspServer(port, video, out / "server-0.log");
  StopOnExit stop_server{server};
  ASSERT_TRUE(waitForLine(server, "ready", 60)) << readFile(server.log);
  const std::string url = "rtsp://127.0.0.1:" + std::to_string(port) + "/drive";
  const fs::path db = out / "diary.db";
  Child rec = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--camera-height", "1.4",
                           "--detector", "hog", "--no-clips", url},
                          out / "record.log");
  ASSERT_GT(rec.pid, 0);
  StopOnExit stop_rec{rec};
  // The served stream starts when the recorder's session does.
  ASSERT_TRUE(waitForLine(server, "playing", kStartTimeoutS)) << readFile(rec.log);
  gint64 segment_start_us = g_get_monotonic_time();  // wall time of drive position `segment_from`
  double segment_from = 0;
  double resumed_at[2] = {0, 0};  // drive positions served after each gap
  double reconnect_s[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    const gint64 lose_us = segment_start_us + gint64((lost_at[k] - segment_from) * G_USEC_PER_SEC);
    while (g_get_monotonic_time() < lose_us) {
      int code = 0;
      ASSERT_FALSE(exited(rec, &code)) << "ppd-record ended (" << code << "):\n" << readFile(rec.log);
      g_usleep(50000);
    }
    kill(server.pid, SIGKILL);  // gone, without a goodbye
    waitChild(server, 10);
    const gint64 back_us = g_get_monotonic_time() + 10 * G_USEC_PER_SEC;
    const fs::path rest = out / ("drive-from-" + std::to_string(k + 1) + ".webm");
    ASSERT_EQ(trimVideo(video, rest, lost_at[k] + 10.0, &resumed_at[k]), "");
    while (g_get_monotonic_time() < back_us) g_usleep(20000);
    server = startRtspServer(port, rest, out / ("server-" + std::to_string(k + 1) + ".log"));
    const std::string gap_line = "gap " + std::to_string(k + 1) + ":";
    const bool back = waitForLine(rec, gap_line, 30);
    reconnect_s[k] = double(g_get_monotonic_time() - back_us) / G_USEC_PER_SEC;
    ASSERT_TRUE(back) << "no reconnection within 30 s of the server's return:\n" << readFile(rec.log);
    std::printf("[ gap %d   ] server gone at %.1f s of the drive, back 10 s later at %.1f s; recording again "
                "%.2f s after its return\n",
                k + 1, lost_at[k], resumed_at[k], reconnect_s[k]);
    EXPECT_LT(reconnect_s[k], 5.0) << readFile(rec.log);
    // The new stream started with the recorder's new session.
    ASSERT_TRUE(waitForLine(server, "playing", 5)) << readFile(server.log);
    segment_start_us = back_us + gint64(reconnect_s[k] * G_USEC_PER_SEC);  // its first frame, about
    segment_from = resumed_at[k];
  }
  // Stop just before the served drive ends (its end would be one more
  // loss): the last event ends with the stream, reported at EOS.
  const gint64 end_us = segment_start_us + gint64((duration - segment_from - 0.4) * G_USEC_PER_SEC);
  while (g_get_monotonic_time() < end_us) g_usleep(50000);
  kill(rec.pid, SIGINT);
  const int code = waitChild(rec, kStopTimeoutS);
  const std::string log = readFile(rec.log);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("2 gaps"), std::string::npos) << log;

  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  const auto drives = d.drives();
  ASSERT_EQ(drives.size(), 1u) << "the drive must go on in the same diary drive";
  const auto gaps = d.gaps(drives[0].id);
  ASSERT_EQ(gaps.size(), 2u) << log;
  const auto traj = d.trajectory(drives[0].id);
  ASSERT_FALSE(traj.empty());
  // Running time to drive position: from the first frame until the first
  // gap; after gap k, from its end (the first frame of the new stream, at
  // drive position resumed_at[k]).
  const double rt0 = traj.front().t;
  auto drivePosition = [&](double rt) {
    for (int k = 1; k >= 0; k--)
      if (rt >= gaps[std::size_t(k)].end_running_ns / 1e9) return resumed_at[k] + rt - gaps[std::size_t(k)].end_running_ns / 1e9;
    return rt - rt0;
  };
  for (int k = 0; k < 2; k++) {
    const diary::Gap& g = gaps[std::size_t(k)];
    std::printf("[ gap %d   ] in the diary: %.1f s at running time %.1f s (%s)\n", k + 1, g.seconds(),
                g.start_running_ns / 1e9, g.reason.c_str());
    EXPECT_GE(g.seconds(), 9.5);
    EXPECT_LE(g.seconds(), 10.0 + 3.0 /* timeout */ + 5.0 + 1.0);
    EXPECT_NEAR(drivePosition(g.start_running_ns / 1e9 - 0.01), lost_at[k], 1.5) << "gap " << k + 1;
  }
  // Every event of the drive outside the gaps is in the diary: the same
  // type, overlapping (within 2 s) where the drive had it. The recogniser
  // needs its frames: where the chain processed fewer than 10 a second of
  // video (a sanitizer build on a loaded machine runs at 3-4) the events are
  // not checked, and the test says so; the reconnection above still is.
  unsigned long long processed = 0;
  int hh = 0, mm = 0;
  double ss = 0;
  const std::size_t at = log.rfind("recorded ");
  ASSERT_NE(at, std::string::npos) << log;
  ASSERT_EQ(std::sscanf(log.c_str() + at, "recorded %llu frames, stream %d:%d:%lf", &processed, &hh, &mm, &ss), 4)
      << log;
  const double seen = hh * 3600 + mm * 60 + ss - gaps[0].seconds() - gaps[1].seconds();
  const double rate = seen > 0 ? double(processed) / seen : 0;
  std::printf("[ chain   ] %llu frames processed over %.1f s of video: %.1f a second\n", processed, seen, rate);
  if (rate < 10) {
    std::printf("[ skipped ] the events: the chain processed %.1f frames a second, below the 10 the recogniser "
                "needs\n", rate);
    return;
  }
  const std::vector<diary::Event> events = d.events();
  for (const diary::Event& e : events)
    std::printf("[ diary   ] %s %.1f - %.1f s of the drive\n", e.type.c_str(),
                drivePosition(e.start_running_ns / 1e9), drivePosition(e.end_running_ns / 1e9));
  for (const TruthEvent& t : truth_events) {
    bool in_gap = false;
    for (int k = 0; k < 2; k++) in_gap |= t.end > lost_at[k] && t.start < resumed_at[k];
    if (in_gap) continue;
    bool found = false;
    for (const diary::Event& e : events)
      found |= e.type == t.type && drivePosition(e.start_running_ns / 1e9) < t.end + 2.0 &&
               drivePosition(e.end_running_ns / 1e9) > t.start - 2.0;
    EXPECT_TRUE(found) << t.type << " " << t.start << " - " << t.end << " s is not in the diary\n" << log;
  }
}

// The V4L2 path (v4l2.sh's) without a device: PPD_RECORD_V4L2_SOURCE puts a
// live camera look-alike where v4l2src goes — MJPEG at 30 fps, as most
// webcams send — and the rest is ppd-record's own: decodebin, the leaky
// queue, the chain, the diary. Not tested: v4l2src itself, a real device's
// format negotiation and its clock.
TEST_F(PpdRecord, AV4l2CameraLookAlikeIsRecordedLiveUntilSigint) {
  const fs::path out = testFolder("v4l2");
  const fs::path db = out / "diary.db";
  g_setenv("PPD_RECORD_V4L2_SOURCE",
           "ppdsimsrc scenario=sudden-acceleration seed=2 is-live=true ! capsfilter "
           "caps=video/x-raw,width=640,height=360,framerate=30/1 ! videoconvert ! jpegenc quality=80",
           TRUE);
  Child c = startRecord({"--diary", db.string(), "--fx", "554.256", "--fy", "554.256", "--detector", "hog",
                         "/dev/video-ppd-test"},
                        out / "record.log");
  g_unsetenv("PPD_RECORD_V4L2_SOURCE");
  ASSERT_GT(c.pid, 0);
  StopOnExit stop{c};
  ASSERT_EQ(waitForTrajectory(c, db, 4), "");
  kill(c.pid, SIGINT);
  const int code = waitChild(c, kStopTimeoutS);
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("latency "), std::string::npos) << "not handled as live:\n" << log;
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  EXPECT_GT(d.drives()[0].totals.duration, 1.0);
  EXPECT_NE(d.drives()[0].info.camera_json.find("\"width\":640"), std::string::npos) << d.drives()[0].info.camera_json;
}

TEST_F(PpdRecord, AMissingSourceExitsOneAndSaysSo) {
  const fs::path out = testFolder("missing");
  const fs::path missing = out / "no-such-drive.mp4";
  Child c = startRecord({"--diary", (out / "diary.db").string(), missing.string()}, out / "record.log");
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(waitChild(c, 60), 1);
  const std::string log = readFile(c.log);
  EXPECT_NE(log.find("no such file"), std::string::npos) << log;
  EXPECT_NE(log.find(missing.string()), std::string::npos) << log;

  // The same through a URI.
  Child u = startRecord({"--diary", (out / "diary.db").string(), "file://" + missing.string()}, out / "uri.log");
  EXPECT_EQ(waitChild(u, 60), 1);
  EXPECT_NE(readFile(u.log).find("no such file"), std::string::npos) << readFile(u.log);
}

TEST_F(PpdRecord, ASourceThatIsNotVideoExitsOne) {
  const fs::path out = testFolder("text");
  const fs::path text = out / "notes.txt";
  std::ofstream(text) << "This is not a video.\nIt is a shopping list: bread, milk, a dashcam.\n";
  Child c = startRecord({"--diary", (out / "diary.db").string(), text.string()}, out / "record.log");
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(waitChild(c, 120), 1);
  const std::string log = readFile(c.log);
  EXPECT_NE(log.find("error"), std::string::npos) << log;
  EXPECT_NE(log.find("no video stream"), std::string::npos) << log;
}

// A KITTI-style sequence folder (calib.txt, image_0/NNNNNN.png at 10 Hz),
// made from the simulator so that no shared data is needed: the camera
// comes from calib.txt, the drive plays to its end, exit 0.
TEST_F(PpdRecord, AKittiFolderRecordsToItsEnd) {
  const fs::path seq = dir_ / "kitti" / "07";
  fs::create_directories(seq / "image_0");
  // 60 frames from index 5: the range is read from the names.
  const std::string err = runToEos(
      "ppdsimsrc scenario=sudden-acceleration seed=2 num-buffers=60 ! video/x-raw,width=640,height=360,framerate=10/1 "
      "! videoconvert ! video/x-raw,format=GRAY8 ! pngenc ! multifilesink index=5 location=" +
      (seq / "image_0" / "%06d.png").string());
  ASSERT_EQ(err, "");
  std::ofstream(seq / "calib.txt") << "P0: 554.256 0 320 0 0 554.256 180 0 0 0 1 0\n"
                                      "P1: 554.256 0 320 -300 0 554.256 180 0 0 0 1 0\n";
  const fs::path db = dir_ / "kitti" / "diary.db";
  Child c = startRecord({"--diary", db.string(), "--no-clips", "--detector", "hog", seq.string()},
                        dir_ / "kitti" / "record.log");
  ASSERT_GT(c.pid, 0);
  const int code = waitChild(c, kStartTimeoutS);
  const std::string log = readFile(c.log);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("recorded 60 frames"), std::string::npos) << log;
  diary::Diary d(db.string(), diary::Diary::Mode::ReadOnly);
  EXPECT_EQ(d.check(), "ok");
  ASSERT_EQ(d.drives().size(), 1u);
  // 59 intervals of 0.1 s, less the first frames, before the odometry has a pose.
  EXPECT_GT(d.drives()[0].totals.duration, 4.5);
  EXPECT_LT(d.drives()[0].totals.duration, 6.0);
  EXPECT_FALSE(d.trajectory(d.drives()[0].id).empty());
  EXPECT_NE(d.drives()[0].info.camera_json.find("\"width\":640"), std::string::npos) << d.drives()[0].info.camera_json;
}

// A diary folder that cannot be made: nothing would be saved, so the
// recorder stops before the drive (the sink alone would only warn).
TEST_F(PpdRecord, ADiaryThatCannotBeCreatedExitsOne) {
  const fs::path out = testFolder("unwritable");
  std::ofstream(out / "a-file") << "x";
  Child c = startRecord({"--diary", (out / "a-file" / "diary.db").string(), video_.string()}, out / "record.log");
  EXPECT_EQ(waitChild(c, 60), 1);
  EXPECT_NE(readFile(c.log).find("cannot create"), std::string::npos) << readFile(c.log);
}

TEST_F(PpdRecord, UsageErrorsExitTwo) {
  const fs::path out = testFolder("usage");
  Child none = startRecord({}, out / "none.log");
  EXPECT_EQ(waitChild(none, 60), 2);
  Child dnn = startRecord({"--detector", "dnn", video_.string()}, out / "dnn.log");
  EXPECT_EQ(waitChild(dnn, 60), 2);
  EXPECT_NE(readFile(dnn.log).find("--model"), std::string::npos) << readFile(dnn.log);
}

}  // namespace
