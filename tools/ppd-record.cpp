// ppd-record: records a drive into the personal driving diary, from a video
// file, a network stream, a V4L2 camera or a KITTI image sequence, through
// the whole ppd chain (docs/pipelines.md):
//
//   SOURCE ! decode ! [clocksync] ! queue ! videoconvert ! ppdodometry ! queue
//     ! ppddetect ! queue ! ppdtrack ! ppdevents ! ppddiarysink location=DIARY clip-folder=CLIPS
//
//   ppd-record [options] SOURCE
//
// SOURCE is one of
//   - a file path (any container and codec GStreamer decodes) or a URI
//     (file://, http://, https://, rtsp://; uridecodebin picks the source);
//   - a V4L2 device, /dev/videoN (v4l2src; raw or compressed formats);
//   - a KITTI odometry sequence folder (calib.txt with image_2/ or image_0/
//     of NNNNNN.png at 10 Hz), or one of its image folders: its calib.txt is
//     the calibration and the camera height 1.65 m unless given.
//
// Options:
//   --diary FILE          the diary (default diary.db); each run adds a drive
//   --clips DIR           clip folder (default: clips/ beside the diary)
//   --no-clips            no event clips
//   --fx PX --fy PX --cx PX --cy PX   camera intrinsics, pixels of the video
//   --camera-height M     camera height above the road (sets every distance)
//   --camera-pitch DEG    positive looking down
//   --calibration FILE    KITTI calib.txt or OpenCV YAML camera matrix
//                         (ppdodometry calibration=; overrides --fx ...)
//   --ground-calibration FILE   the road homography of ppd-calibrate-ground
//   --no-calibration      a KITTI sequence without its calib.txt and 1.65 m
//                         camera height: measured as from any camera
//   --metas FILE          every frame's metas as JSON lines (ppdmetadump)
//   --save-calibration FILE   the camera as ppdodometry learnt it from the
//                         video (its last ppd-camera message), as a
//                         calibration file --calibration reads back
//   --detector dnn|hog|hog-daimler   (default hog)
//   --model FILE          the DNN model (needed with --detector dnn)
//   --detect-interval N|auto   run the detector every N frames (ppdtrack
//                         fills in); auto: on a thread of its own, as often
//                         as it keeps up, at least every --detect-max-interval
//                         frames; the status line says the rate reached.
//                         Default: auto (no detector every frame is real
//                         time at 720p on two cores)
//   --detect-max-interval N   with auto (default 2)
//   --model-input-size N  the DNN's input square (ppddetect
//                         model-input-size; 0: the model's own)
//   --detect-threads N    OpenCV's threads (ppddetect threads; 0: one core
//                         fewer than the machine has with auto)
//   --events-model FILE   events model written by ppd-train
//   --realtime            play a file at its own speed, as a camera would,
//                         dropping frames when the chain falls behind
//   --queue-frames N      frames a live source may queue before the chain
//                         drops the oldest (default 2: bounds the latency)
//   --latency MS          RTSP jitter buffer (default 200)
//   --reconnect-timeout S an RTSP camera that sends nothing for S seconds
//                         (or fails, or ends) is reconnected (default 3)
//   --no-reconnect        an RTSP camera that goes away ends the recording
//   --eos-timeout S       after Ctrl-C, how long to wait for the diary and
//                         the last clip to be finished (default 30)
//   --quiet               print errors only
//
// Live sources (RTSP, V4L2, and files with --realtime) get a leaky queue
// before the heavy elements, so that when the chain cannot keep up the
// oldest frames are dropped and the latency stays bounded; a file without
// --realtime is read as fast as the chain goes and never drops a frame.
//
// An RTSP camera is read through ppdsrc: when it stops sending it is
// reconnected, with back-off, and the drive goes on in the same diary with
// the gap recorded (the terminal says so when it happens).
//
// For tests without a camera: PPD_RECORD_V4L2_SOURCE, a gst-launch
// description, stands in for v4l2src on a /dev/ SOURCE (which then need not
// exist), e.g. "videotestsrc is-live=true ! capsfilter caps=video/x-raw,format=YUY2".
//
// Ctrl-C (SIGINT) or SIGTERM sends EOS through the pipeline: ppdevents
// reports the events still going on, the diary sink commits them and
// finishes the last clip, and the program exits 0. If that takes longer than
// --eos-timeout, the pipeline is stopped and the exit status is 1 (the diary
// keeps every commit). A second Ctrl-C exits at once (status 130).
//
// Progress goes to stderr about once a second (frames, fps, stream time,
// events, frames dropped and latency on live sources), each event as it is
// recognised, and a summary at the end. An error from the pipeline is
// printed with the element it came from and gives exit status 1; usage
// errors give 2.
//
// Example:
//   ppd-record --fx 1108.5 --fy 1108.5 --camera-height 1.4 --diary out/diary.db drive.mp4
//   ppd-record --detector dnn --model yolox_nano.onnx rtsp://192.168.1.20:8554/cam
//   ppd-record ../shared/data/kitti-odometry/00
//   ppd-diary list out/diary.db
#include "ppd/odometry/kitti.hpp"

#include <gst/gst.h>
#include <ppd/ppdmeta.h>

#include <glib-unix.h>
#include <glib/gstdio.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (ppd_record_debug);
#define GST_CAT_DEFAULT ppd_record_debug

namespace {

enum class SourceKind { Uri, V4l2, Kitti };

struct Options {
  std::string source;
  std::string diary = "diary.db";
  std::string clips;  // "" : beside the diary
  bool no_clips = false;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double camera_height = 0, camera_pitch = NAN;
  std::string calibration, ground_calibration;
  bool no_calibration = false;
  std::string metas;
  std::string save_calibration;
  std::string detector = "hog";
  std::string model;
  int detect_interval = -1;      // -1: the element's default; 0: auto
  int detect_max_interval = 0;   // 0: the element's default
  int model_input_size = -1;     // -1: the element's default
  int detect_threads = -2;       // -2: the element's default
  std::string events_model;
  bool realtime = false;
  int queue_frames = 2;
  int latency_ms = 200;
  double reconnect_timeout_s = 3;
  bool reconnect = true;
  int eos_timeout_s = 30;
  bool quiet = false;
};

struct Source {
  SourceKind kind = SourceKind::Uri;
  std::string uri;                      // Uri
  std::string device;                   // V4l2
  std::string v4l2_stand_in;            // V4l2: a description replacing v4l2src (tests)
  std::string kitti_images, kitti_calib;  // Kitti
  int kitti_first = 0, kitti_last = 0;
  bool live = false;
};

struct Recorder {
  Options opt;
  Source src;
  GstElement *pipeline = nullptr;
  GstElement *head = nullptr;        // where the decoded video enters the chain
  GstElement *entry_queue = nullptr;
  GstElement *mid_queue = nullptr;
  GstElement *sink = nullptr;
  GMainLoop *loop = nullptr;
  std::atomic<bool> video_linked{false};  // set by a streaming thread
  bool tty = false;
  int exit_status = 0;
  int signals = 0;
  guint progress_id = 0;

  // Written by the streaming threads, read by the main loop.
  // Into and out of the entry queue and the one after the odometry (both
  // leaky on live sources): what went in and neither came out nor waits
  // was dropped.
  struct QueueCount {
    std::atomic<guint64> in{0}, out{0};
  } entry_count, mid_count;
  std::atomic<guint64> frames{0};       // into the diary sink
  std::atomic<gint64> stream_time{-1};  // of the last frame at the sink, ns
  std::atomic<gint64> lag{-1};          // live: capture to the sink, ns
  int gaps = 0;                         // reconnections of the source
  GstSegment sink_segment;              // the sink pad's streaming thread only

  gint64 start_us = 0, tick_us = 0;
  guint64 tick_frames = 0;
  std::map<guint64, std::string> events;  // id -> type
  GstStructure *camera = nullptr;          // ppdodometry's last ppd-camera
  double detect_every = 0;                 // ppddetect's last ppd-detect-rate (interval=auto)
  guint64 detect_frames = 0, detections = 0;
  std::map<std::string, int> per_type;
};

void usage(FILE *out) {
  std::fputs(
      "usage: ppd-record [options] SOURCE\n"
      "  SOURCE: a video file or URI (file://, http://, rtsp://), a V4L2 device (/dev/videoN),\n"
      "          or a KITTI sequence folder (calib.txt, image_2/ or image_0/)\n"
      "  --diary FILE (diary.db)  --clips DIR (clips/ beside the diary)  --no-clips\n"
      "  --fx PX --fy PX --cx PX --cy PX  --camera-height M  --camera-pitch DEG\n"
      "  --calibration FILE  --ground-calibration FILE  --no-calibration  --metas FILE\n"
      "  --save-calibration FILE\n"
      "  --detector dnn|hog|hog-daimler  --model FILE  --detect-interval N|auto\n"
      "  --detect-max-interval N  --model-input-size N  --detect-threads N  --events-model FILE\n"
      "  --realtime  --queue-frames N (2)  --latency MS (200)  --eos-timeout S (30)  --quiet\n"
      "  --reconnect-timeout S (3)  --no-reconnect\n",
      out);
}

bool parseDouble(const char *s, double &v) {
  char *end = nullptr;
  errno = 0;
  v = std::strtod(s, &end);
  return errno == 0 && end != s && *end == '\0' && std::isfinite(v);
}

bool parseInt(const char *s, int &v, int lo, int hi) {
  char *end = nullptr;
  errno = 0;
  const long l = std::strtol(s, &end, 10);
  if (errno || end == s || *end || l < lo || l > hi) return false;
  v = int(l);
  return true;
}

// Returns false (after a message) on a usage error.
bool parseArgs(int argc, char **argv, Options &o) {
  std::vector<std::string> positional;
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> const char * {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "ppd-record: %s needs a value\n", a.c_str());
        return nullptr;
      }
      return argv[++i];
    };
    auto number = [&](double &d, double lo) {
      const char *v = value();
      if (!v) return false;
      if (!parseDouble(v, d) || d < lo) {
        std::fprintf(stderr, "ppd-record: %s: not a valid number: %s\n", a.c_str(), v);
        return false;
      }
      return true;
    };
    auto integer = [&](int &n, int lo, int hi) {
      const char *v = value();
      if (!v) return false;
      if (!parseInt(v, n, lo, hi)) {
        std::fprintf(stderr, "ppd-record: %s: expected an integer from %d to %d: %s\n", a.c_str(), lo, hi, v);
        return false;
      }
      return true;
    };
    auto text = [&](std::string &s) {
      const char *v = value();
      if (!v) return false;
      s = v;
      return true;
    };
    bool ok = true;
    if (a == "--help" || a == "-h") {
      usage(stdout);
      std::exit(0);
    } else if (a == "--diary") ok = text(o.diary);
    else if (a == "--clips") ok = text(o.clips);
    else if (a == "--no-clips") o.no_clips = true;
    else if (a == "--fx") ok = number(o.fx, 1);
    else if (a == "--fy") ok = number(o.fy, 1);
    else if (a == "--cx") ok = number(o.cx, 0);
    else if (a == "--cy") ok = number(o.cy, 0);
    else if (a == "--camera-height") ok = number(o.camera_height, 0.2);
    else if (a == "--camera-pitch") ok = number(o.camera_pitch, -30);
    else if (a == "--calibration") ok = text(o.calibration);
    else if (a == "--ground-calibration") ok = text(o.ground_calibration);
    else if (a == "--no-calibration") o.no_calibration = true;
    else if (a == "--metas") ok = text(o.metas);
    else if (a == "--save-calibration") ok = text(o.save_calibration);
    else if (a == "--detector") ok = text(o.detector);
    else if (a == "--model") ok = text(o.model);
    else if (a == "--detect-interval" && i + 1 < argc && !std::strcmp(argv[i + 1], "auto")) {
      o.detect_interval = 0;
      i++;
    } else if (a == "--detect-interval") ok = integer(o.detect_interval, 1, 1000);
    else if (a == "--detect-max-interval") ok = integer(o.detect_max_interval, 1, 1000);
    else if (a == "--model-input-size") ok = integer(o.model_input_size, 0, 1280);
    else if (a == "--detect-threads") ok = integer(o.detect_threads, -1, 256);
    else if (a == "--events-model") ok = text(o.events_model);
    else if (a == "--realtime") o.realtime = true;
    else if (a == "--queue-frames") ok = integer(o.queue_frames, 1, 1000);
    else if (a == "--latency") ok = integer(o.latency_ms, 0, 60000);
    else if (a == "--reconnect-timeout") ok = number(o.reconnect_timeout_s, 0.1);
    else if (a == "--no-reconnect") o.reconnect = false;
    else if (a == "--eos-timeout") ok = integer(o.eos_timeout_s, 1, 3600);
    else if (a == "--quiet" || a == "-q") o.quiet = true;
    else if (a.size() > 1 && a[0] == '-') {
      std::fprintf(stderr, "ppd-record: unknown option %s\n", a.c_str());
      ok = false;
    } else positional.push_back(a);
    if (!ok) return false;
  }
  if (positional.size() != 1) {
    usage(stderr);
    return false;
  }
  o.source = positional[0];
  if (o.detector == "hog") o.detector = "hog-dalal-triggs";
  if (o.detector != "dnn" && o.detector != "hog-dalal-triggs" && o.detector != "hog-daimler") {
    std::fprintf(stderr, "ppd-record: --detector is dnn, hog or hog-daimler, not %s\n", o.detector.c_str());
    return false;
  }
  if (o.detector == "dnn" && o.model.empty()) {
    std::fprintf(stderr, "ppd-record: --detector dnn needs --model FILE (e.g. yolox_nano.onnx)\n");
    return false;
  }
  if (!std::isnan(o.camera_pitch) && o.camera_pitch > 30) {
    std::fprintf(stderr, "ppd-record: --camera-pitch is from -30 to 30 degrees\n");
    return false;
  }
  return true;
}

// The NNNNNN.png range of a KITTI image folder; false when it has none.
bool kittiRange(const std::string &dir, int &first, int &last) {
  GDir *d = g_dir_open(dir.c_str(), 0, nullptr);
  if (!d) return false;
  first = INT_MAX;
  last = -1;
  while (const char *name = g_dir_read_name(d)) {
    if (std::strlen(name) != 10 || !g_str_has_suffix(name, ".png")) continue;
    bool digits = true;
    for (int i = 0; i < 6; i++) digits = digits && g_ascii_isdigit(name[i]);
    if (!digits) continue;
    const int n = std::atoi(name);
    first = std::min(first, n);
    last = std::max(last, n);
  }
  g_dir_close(d);
  return last >= 0;
}

// What SOURCE is; false (after a message) when it is nothing we can read.
bool classifySource(const Options &o, Source &s) {
  const std::string &in = o.source;
  if (gst_uri_is_valid(in.c_str())) {
    s.kind = SourceKind::Uri;
    s.uri = in;
    // A network camera: pace and drop as live. (A file:// or http:// file
    // is read as fast as the chain goes unless --realtime.)
    s.live = g_str_has_prefix(in.c_str(), "rtsp");
    if (g_str_has_prefix(in.c_str(), "file://")) {
      gchar *path = g_filename_from_uri(in.c_str(), nullptr, nullptr);
      const bool exists = path && g_file_test(path, G_FILE_TEST_EXISTS);
      if (!exists) std::fprintf(stderr, "ppd-record: no such file: %s\n", path ? path : in.c_str());
      g_free(path);
      if (!exists) return false;
    }
    return true;
  }
  const char *stand_in = g_getenv("PPD_RECORD_V4L2_SOURCE");
  if (g_str_has_prefix(in.c_str(), "/dev/") && stand_in && *stand_in) {
    s.kind = SourceKind::V4l2;
    s.device = in;
    s.v4l2_stand_in = stand_in;
    s.live = true;
    return true;
  }
  if (!g_file_test(in.c_str(), G_FILE_TEST_EXISTS)) {
    std::fprintf(stderr, "ppd-record: no such file or device: %s\n", in.c_str());
    return false;
  }
  if (g_str_has_prefix(in.c_str(), "/dev/")) {
    s.kind = SourceKind::V4l2;
    s.device = in;
    s.live = true;
    return true;
  }
  if (g_file_test(in.c_str(), G_FILE_TEST_IS_DIR)) {
    s.kind = SourceKind::Kitti;
    gchar *calib = g_build_filename(in.c_str(), "calib.txt", nullptr);
    std::string images;
    if (g_file_test(calib, G_FILE_TEST_EXISTS)) {
      // Colour (image_2) for the detector when the sequence has it.
      for (const char *sub : {"image_2", "image_0"}) {
        gchar *dir = g_build_filename(in.c_str(), sub, nullptr);
        if (images.empty() && kittiRange(dir, s.kitti_first, s.kitti_last)) images = dir;
        g_free(dir);
      }
    } else {
      // An image folder itself: the calibration is one level up.
      gchar *parent = g_path_get_dirname(in.c_str());
      g_free(calib);
      calib = g_build_filename(parent, "calib.txt", nullptr);
      g_free(parent);
      if (g_file_test(calib, G_FILE_TEST_EXISTS) && kittiRange(in, s.kitti_first, s.kitti_last)) images = in;
    }
    s.kitti_calib = calib;
    g_free(calib);
    if (images.empty()) {
      std::fprintf(stderr,
                   "ppd-record: %s is a folder but not a KITTI sequence (calib.txt with image_2/ or "
                   "image_0/ of NNNNNN.png)\n",
                   in.c_str());
      return false;
    }
    s.kitti_images = images;
    return true;
  }
  gchar *uri = gst_filename_to_uri(in.c_str(), nullptr);
  s.kind = SourceKind::Uri;
  s.uri = uri ? uri : "";
  g_free(uri);
  return !s.uri.empty();
}

GstElement *make(const char *factory, const char *name = nullptr) {
  GstElement *e = gst_element_factory_make(factory, name);
  if (!e)
    std::fprintf(stderr,
                 "ppd-record: the GStreamer element '%s' is missing (%s)\n", factory,
                 g_str_has_prefix(factory, "ppd")
                     ? "is GST_PLUGIN_PATH set to the ppd plugin's folder?"
                     : "install the GStreamer plugin package that has it");
  return e;
}

std::string clockString(gint64 ns) {
  if (ns < 0) return "-";
  // In tenths first, so that 59.96 s reads 0:01:00.0, not 0:00:60.0.
  const gint64 tenths = (ns + GST_SECOND / 20) / (GST_SECOND / 10);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%d:%02d:%02d.%d", int(tenths / 36000), int(tenths / 600 % 60),
                int(tenths / 10 % 60), int(tenths % 10));
  return buf;
}

// A line of its own, clearing the progress line a terminal shows.
void printLine(Recorder &r, const std::string &line) {
  std::fprintf(stderr, "%s%s\n", r.tty ? "\r\033[K" : "", line.c_str());
}

GstPadProbeReturn countBuffer(GstPad *, GstPadProbeInfo *, gpointer data) {
  (*static_cast<std::atomic<guint64> *>(data))++;
  return GST_PAD_PROBE_OK;
}

// Counts the buffers into and out of `queue`.
void countQueue(GstElement *queue, Recorder::QueueCount &count) {
  for (const char *name : {"sink", "src"}) {
    GstPad *pad = gst_element_get_static_pad(queue, name);
    gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, countBuffer, name[1] == 'i' ? &count.in : &count.out, nullptr);
    gst_object_unref(pad);
  }
}

gint64 droppedIn(GstElement *queue, const Recorder::QueueCount &count) {
  guint level = 0;
  g_object_get(queue, "current-level-buffers", &level, nullptr);
  return std::max<gint64>(0, gint64(count.in) - gint64(count.out) - gint64(level));
}

// Frames, stream time and (live) lag at the diary sink.
GstPadProbeReturn atSink(GstPad *pad, GstPadProbeInfo *info, gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  if (GST_PAD_PROBE_INFO_TYPE(info) & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    GstEvent *ev = GST_PAD_PROBE_INFO_EVENT(info);
    if (GST_EVENT_TYPE(ev) == GST_EVENT_SEGMENT) gst_event_copy_segment(ev, &r.sink_segment);
    return GST_PAD_PROBE_OK;
  }
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER(info);
  r.frames++;
  const GstClockTime pts = GST_BUFFER_PTS(buf);
  if (!GST_CLOCK_TIME_IS_VALID(pts) || r.sink_segment.format != GST_FORMAT_TIME) return GST_PAD_PROBE_OK;
  const guint64 st = gst_segment_to_stream_time(&r.sink_segment, GST_FORMAT_TIME, pts);
  if (GST_CLOCK_TIME_IS_VALID(st)) r.stream_time = gint64(st);
  if (r.src.live) {
    GstElement *parent = gst_pad_get_parent_element(pad);
    GstClock *clock = parent ? gst_element_get_clock(parent) : nullptr;
    if (clock) {
      const GstClockTime now = gst_clock_get_time(clock) - gst_element_get_base_time(parent);
      const guint64 rt = gst_segment_to_running_time(&r.sink_segment, GST_FORMAT_TIME, pts);
      if (GST_CLOCK_TIME_IS_VALID(rt)) r.lag = gint64(now) - gint64(rt);
      gst_object_unref(clock);
    }
    if (parent) gst_object_unref(parent);
  }
  return GST_PAD_PROBE_OK;
}

std::string eventLine(const PpdEvent &e, bool update) {
  const char *type = ppd_event_get_event_type_name(&e);
  const char *cause = e.cause != PPD_OBJECT_CLASS_NONE ? ppd_object_class_get_nick(e.cause) : nullptr;
  char buf[256];
  std::snprintf(buf, sizeof buf, "event %" G_GUINT64_FORMAT "%s: %s  %s - %s  %.0f km/h  P %.2f%s%s", e.id,
                update ? " (updated)" : "", type ? type : "?",
                clockString(GST_CLOCK_TIME_IS_VALID(e.start_stream_time) ? gint64(e.start_stream_time) : -1).c_str(),
                clockString(GST_CLOCK_TIME_IS_VALID(e.end_stream_time) ? gint64(e.end_stream_time) : -1).c_str(),
                e.mean_speed * 3.6, e.confidence, cause ? "  cause: " : "", cause ? cause : "");
  return buf;
}

// A ppd-camera message's figures, and where each came from.
struct CameraMessage {
  ppd::odo::CameraEstimate camera;
  std::string focal_from, height_from, pitch_from;
};

CameraMessage parseCamera(const GstStructure *s) {
  CameraMessage c;
  ppd::odo::CameraEstimate &e = c.camera;
  double pitch = 0, pitch_sigma = 0;
  gst_structure_get_int(s, "width", &e.intrinsics.width);
  gst_structure_get_int(s, "height", &e.intrinsics.height);
  gst_structure_get_double(s, "fx", &e.intrinsics.fx);
  gst_structure_get_double(s, "fy", &e.intrinsics.fy);
  gst_structure_get_double(s, "cx", &e.intrinsics.cx);
  gst_structure_get_double(s, "cy", &e.intrinsics.cy);
  gst_structure_get_double(s, "focal-sigma", &e.focal_sigma);
  gst_structure_get_double(s, "camera-height", &e.mount.height);
  gst_structure_get_double(s, "camera-height-sigma", &e.height_sigma);
  gst_structure_get_double(s, "camera-pitch", &pitch);
  gst_structure_get_double(s, "camera-pitch-sigma", &pitch_sigma);
  e.mount.pitch = pitch * G_PI / 180;
  e.pitch_sigma = pitch_sigma * G_PI / 180;
  const auto text = [s](const char *field) {
    const char *v = gst_structure_get_string(s, field);
    return std::string(v ? v : "?");
  };
  c.focal_from = text("focal-from");
  c.height_from = text("camera-height-from");
  c.pitch_from = text("camera-pitch-from");
  e.focal_measured = c.focal_from == "turns";
  e.height_measured = c.height_from == "lane-width";
  e.horizon_from_lanes = c.pitch_from == "lane-lines";
  e.pitch_measured = e.horizon_from_lanes || c.pitch_from == "travel";
  return c;
}

// What ppdodometry learnt of the camera, for a person.
std::string cameraLine(const CameraMessage &c) {
  const ppd::odo::CameraEstimate &e = c.camera;
  const double fx = e.intrinsics.fx;
  const double hfov = e.intrinsics.width > 0 && fx > 0 ? 2 * std::atan(0.5 * e.intrinsics.width / fx) * 180 / G_PI : 0;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "camera: focal length %.0f px (%.0f deg wide; +-%.0f %%, %s), height %.2f m (+-%.2f, %s), "
                "pitch %.1f deg (+-%.1f, %s)",
                fx, hfov, 100 * e.focal_sigma, c.focal_from.c_str(), e.mount.height, e.height_sigma,
                c.height_from.c_str(), e.mount.pitch * 180 / G_PI, e.pitch_sigma * 180 / G_PI, c.pitch_from.c_str());
  return buf;
}

// Writes the last ppd-camera as a calibration file; false after a message.
bool saveCalibration(const Recorder &r) {
  if (!r.camera) {
    std::fprintf(stderr, "ppd-record: no camera estimate to save (the odometry learnt nothing: a calibration "
                         "given, or no frame)\n");
    return false;
  }
  try {
    ppd::odo::writeCameraCalibration(r.opt.save_calibration, parseCamera(r.camera).camera);
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "ppd-record: %s\n", ex.what());
    return false;
  }
  if (!r.opt.quiet) std::fprintf(stderr, "calibration: %s\n", r.opt.save_calibration.c_str());
  return true;
}

gboolean onBus(GstBus *, GstMessage *msg, gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  switch (GST_MESSAGE_TYPE(msg)) {
    case GST_MESSAGE_ERROR: {
      GError *err = nullptr;
      gchar *debug = nullptr;
      gst_message_parse_error(msg, &err, &debug);
      gchar *from = gst_object_get_path_string(GST_MESSAGE_SRC(msg));
      printLine(r, std::string("ppd-record: error: ") + err->message + " (from " + from + ")");
      // The details help; a decoder's dump of codec headers does not.
      if (debug) std::fprintf(stderr, "  %.400s%s\n", debug, std::strlen(debug) > 400 ? " ..." : "");
      // decodebin words "nothing decodable" as a missing plug-in even when
      // the file has no video at all (an audio file): say what it means here.
      if (!r.video_linked &&
          (g_error_matches(err, GST_CORE_ERROR, GST_CORE_ERROR_MISSING_PLUGIN) ||
           g_error_matches(err, GST_STREAM_ERROR, GST_STREAM_ERROR_CODEC_NOT_FOUND) ||
           g_error_matches(err, GST_STREAM_ERROR, GST_STREAM_ERROR_TYPE_NOT_FOUND)))
        printLine(r, "ppd-record: " + r.opt.source + " has no video stream that GStreamer can decode here");
      g_free(from);
      g_free(debug);
      g_error_free(err);
      r.exit_status = 1;
      g_main_loop_quit(r.loop);
      break;
    }
    case GST_MESSAGE_WARNING: {
      GError *err = nullptr;
      gst_message_parse_warning(msg, &err, nullptr);
      gchar *from = gst_object_get_path_string(GST_MESSAGE_SRC(msg));
      printLine(r, std::string("ppd-record: warning: ") + err->message + " (from " + from + ")");
      g_free(from);
      g_error_free(err);
      break;
    }
    case GST_MESSAGE_EOS:
      g_main_loop_quit(r.loop);
      break;
    case GST_MESSAGE_ELEMENT: {
      const GstStructure *s = gst_message_get_structure(msg);
      GstClockTime lost, resumed;
      if (ppd_gap_from_structure(s, &lost, &resumed, nullptr)) {
        r.gaps++;
        char line[160];
        std::snprintf(line, sizeof line, "gap %d: no video from %s for %.1f s; recording again", r.gaps,
                      clockString(gint64(lost)).c_str(), double(resumed - lost) / GST_SECOND);
        if (!r.opt.quiet) printLine(r, line);
        break;
      }
      if (s && gst_structure_has_name(s, "ppd-source-lost")) {
        int attempts = 0;
        double retry = 0;
        gst_structure_get_int(s, "attempts", &attempts);
        gst_structure_get_double(s, "retry-in", &retry);
        const char *reason = gst_structure_get_string(s, "reason");
        char line[256];
        std::snprintf(line, sizeof line, "source lost (%s)%s; reconnecting in %.1f s", reason ? reason : "?",
                      attempts > 0 ? (", attempt " + std::to_string(attempts) + " failed").c_str() : "", retry);
        if (!r.opt.quiet) printLine(r, line);
        break;
      }
      if (s && gst_structure_has_name(s, "ppd-detect-rate")) {
        guint frames = 0, detections = 0;
        gst_structure_get_uint(s, "frames", &frames);
        gst_structure_get_uint(s, "detections", &detections);
        gst_structure_get_double(s, "mean-interval", &r.detect_every);
        r.detect_frames += frames;
        r.detections += detections;
        break;
      }
      if (s && gst_structure_has_name(s, "ppd-camera")) {
        // Said when a figure is first measured rather than assumed, and at the end.
        const CameraMessage now = parseCamera(s);
        bool news = !r.camera;
        if (r.camera) {
          const CameraMessage before = parseCamera(r.camera);
          news = now.focal_from != before.focal_from || now.height_from != before.height_from ||
                 now.pitch_from != before.pitch_from;
          gst_structure_free(r.camera);
        }
        r.camera = gst_structure_copy(s);
        gboolean final = FALSE;
        gst_structure_get_boolean(s, "final", &final);
        if ((final || news) && !r.opt.quiet) printLine(r, cameraLine(now));
        break;
      }
      PpdEvent e;
      if (!s || !ppd_event_from_structure(s, &e)) break;
      const char *type = ppd_event_get_event_type_name(&e);
      const bool update = r.events.count(e.id) > 0;
      if (!update) r.per_type[type ? type : "?"]++;
      r.events[e.id] = type ? type : "?";
      if (!r.opt.quiet) printLine(r, eventLine(e, update));
      break;
    }
    case GST_MESSAGE_LATENCY:
      gst_bin_recalculate_latency(GST_BIN(r.pipeline));
      break;
    case GST_MESSAGE_CLOCK_LOST:
      // The clock provider went away (a live source restarted): pick another.
      gst_element_set_state(r.pipeline, GST_STATE_PAUSED);
      gst_element_set_state(r.pipeline, GST_STATE_PLAYING);
      break;
    default:
      break;
  }
  return G_SOURCE_CONTINUE;
}

gboolean onProgress(gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  const gint64 now = g_get_monotonic_time();
  const guint64 frames = r.frames;
  const double dt = double(now - r.tick_us) / G_USEC_PER_SEC;
  const double fps = dt > 0 ? double(frames - r.tick_frames) / dt : 0;
  r.tick_us = now;
  r.tick_frames = frames;
  char buf[256];
  int n = std::snprintf(buf, sizeof buf, "frames %" G_GUINT64_FORMAT "  %.1f fps  stream %s  events %zu", frames,
                        fps, clockString(r.stream_time).c_str(), r.events.size());
  if (r.detect_every > 0) n += std::snprintf(buf + n, sizeof buf - n, "  detect 1/%.1f", r.detect_every);
  if (r.src.live && r.entry_queue) {
    const gint64 dropped = droppedIn(r.entry_queue, r.entry_count) + droppedIn(r.mid_queue, r.mid_count);
    n += std::snprintf(buf + n, sizeof buf - n, "  dropped %" G_GINT64_FORMAT, dropped);
    if (r.lag >= 0) std::snprintf(buf + n, sizeof buf - n, "  latency %.2f s", double(r.lag) / GST_SECOND);
  }
  if (r.tty) std::fprintf(stderr, "\r\033[K%s", buf);
  else std::fprintf(stderr, "%s\n", buf);
  return G_SOURCE_CONTINUE;
}

gboolean onEosTimeout(gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  printLine(r, "ppd-record: the pipeline did not finish within " + std::to_string(r.opt.eos_timeout_s) +
                   " s; stopping it (the diary keeps every commit, the last clip may be lost)");
  r.exit_status = 1;
  g_main_loop_quit(r.loop);
  return G_SOURCE_REMOVE;
}

gboolean onSignal(gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  if (++r.signals > 1) {
    // The user does not want to wait: the diary's commits are on disk
    // already (WAL, synchronous=FULL); only the open clip is lost.
    printLine(r, "ppd-record: aborted");
    _exit(130);
  }
  if (!r.opt.quiet)
    printLine(r, "ppd-record: stopping: finishing the diary and the last clip (again to abort)");
  // EOS from the sources, so that every element finishes its work in order.
  gst_element_send_event(r.pipeline, gst_event_new_eos());
  g_timeout_add_seconds(guint(r.opt.eos_timeout_s), onEosTimeout, &r);
  return G_SOURCE_CONTINUE;
}

// The decoder's pads: the first raw video one goes into the chain.
void onPadAdded(GstElement *, GstPad *pad, gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  GstCaps *caps = gst_pad_get_current_caps(pad);
  if (!caps) caps = gst_pad_query_caps(pad, nullptr);
  const GstStructure *s = caps && !gst_caps_is_empty(caps) ? gst_caps_get_structure(caps, 0) : nullptr;
  const bool video = s && g_str_has_prefix(gst_structure_get_name(s), "video/");
  if (caps) gst_caps_unref(caps);
  if (!video || r.video_linked) {
    GST_INFO("not linking %s:%s (%s)", GST_DEBUG_PAD_NAME(pad), video ? "a second video stream" : "not video");
    return;
  }
  GstPad *sinkpad = gst_element_get_static_pad(r.head, "sink");
  const GstPadLinkReturn ret = gst_pad_link(pad, sinkpad);
  if (ret == GST_PAD_LINK_OK) r.video_linked = true;
  else GST_WARNING("cannot link %s:%s: %s", GST_DEBUG_PAD_NAME(pad), gst_pad_link_get_name(ret));
  gst_object_unref(sinkpad);
}

// All streams are known: no video among them is an error.
void onNoMorePads(GstElement *decoder, gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  if (!r.video_linked)
    GST_ELEMENT_ERROR(decoder, STREAM, WRONG_TYPE, ("%s has no video stream that can be decoded", r.opt.source.c_str()),
                      (nullptr));
}

void onSourceSetup(GstElement *, GstElement *source, gpointer data) {
  Recorder &r = *static_cast<Recorder *>(data);
  // rtspsrc buffers 2 s by default: a diary wants it closer to real time.
  if (g_object_class_find_property(G_OBJECT_GET_CLASS(source), "latency"))
    g_object_set(source, "latency", guint(r.opt.latency_ms), nullptr);
}

void setDouble(GstElement *e, const char *prop, double v) {
  if (v > 0) g_object_set(e, prop, v, nullptr);
}

// Builds the pipeline; false (after a message) when an element is missing.
bool build(Recorder &r) {
  const Options &o = r.opt;
  r.pipeline = gst_pipeline_new("ppd-record");
  // What the elements say while stopping (events the diary could not save
  // on a full disk) must reach the terminal, not be flushed with the bus.
  gst_pipeline_set_auto_flush_bus(GST_PIPELINE(r.pipeline), FALSE);
  GstBin *bin = GST_BIN(r.pipeline);

  // The source and its decoder, ending at `decoded` (static) or at pads
  // linked when they appear (uridecodebin, decodebin).
  GstElement *decoded = nullptr, *dynamic = nullptr;
  if (r.src.kind == SourceKind::Uri && r.src.live && o.reconnect) {
    // A network camera: rebuilt when it goes away (docs/pipelines.md).
    decoded = make("ppdsrc", "source");
    if (!decoded) return false;
    g_object_set(decoded, "uri", r.src.uri.c_str(), "latency", guint(o.latency_ms), "timeout",
                 o.reconnect_timeout_s, nullptr);
    gst_bin_add(bin, decoded);
    r.video_linked = true;
  } else if (r.src.kind == SourceKind::Uri) {
    dynamic = make("uridecodebin", "source");
    if (!dynamic) return false;
    GstCaps *caps = gst_caps_from_string("video/x-raw(ANY)");
    // Only video is decoded and exposed: audio and subtitles are left alone.
    g_object_set(dynamic, "uri", r.src.uri.c_str(), "caps", caps, "expose-all-streams", FALSE, nullptr);
    gst_caps_unref(caps);
    g_signal_connect(dynamic, "source-setup", G_CALLBACK(onSourceSetup), &r);
    gst_bin_add(bin, dynamic);
  } else if (r.src.kind == SourceKind::V4l2) {
    GstElement *v4l2 = nullptr;
    if (!r.src.v4l2_stand_in.empty()) {
      // A test's stand-in camera: the rest of the V4L2 path is the same.
      GError *err = nullptr;
      v4l2 = gst_parse_bin_from_description(r.src.v4l2_stand_in.c_str(), TRUE, &err);
      if (!v4l2) {
        std::fprintf(stderr, "ppd-record: PPD_RECORD_V4L2_SOURCE: %s\n", err ? err->message : "unusable");
        g_clear_error(&err);
        return false;
      }
      gst_object_set_name(GST_OBJECT(v4l2), "source");
    } else {
      v4l2 = make("v4l2src", "source");
      if (v4l2) g_object_set(v4l2, "device", r.src.device.c_str(), nullptr);
    }
    dynamic = make("decodebin", "decode");
    if (!v4l2 || !dynamic) return false;
    gst_bin_add_many(bin, v4l2, dynamic, nullptr);
    if (!gst_element_link(v4l2, dynamic)) return false;
  } else {
    GstElement *files = make("multifilesrc", "source");
    decoded = make("pngdec", "decode");
    if (!files || !decoded) return false;
    gchar *location = g_build_filename(r.src.kitti_images.c_str(), "%06d.png", nullptr);
    GstCaps *caps = gst_caps_from_string("image/png,framerate=10/1");
    g_object_set(files, "location", location, "index", r.src.kitti_first, "stop-index", r.src.kitti_last, "caps",
                 caps, nullptr);
    gst_caps_unref(caps);
    g_free(location);
    gst_bin_add_many(bin, files, decoded, nullptr);
    if (!gst_element_link(files, decoded)) return false;
  }
  if (dynamic) {
    g_signal_connect(dynamic, "pad-added", G_CALLBACK(onPadAdded), &r);
    g_signal_connect(dynamic, "no-more-pads", G_CALLBACK(onNoMorePads), &r);
  }

  std::vector<GstElement *> chain;
  if (o.realtime) {
    // A file at its own pace: the frames are released at their timestamps,
    // as a camera would deliver them, and the leaky queue drops from there.
    GstElement *sync = make("clocksync", "realtime");
    if (!sync) return false;
    chain.push_back(sync);
  }
  r.entry_queue = make("queue", "entry");
  GstElement *convert = make("videoconvert", "convert");
  GstElement *format = make("capsfilter", "format");
  GstElement *odometry = make("ppdodometry", "odometry");
  GstElement *mid_queue = r.mid_queue = make("queue", "analysis");
  GstElement *detect = make("ppddetect", "detect");
  GstElement *tail_queue = make("queue", "tracking");
  GstElement *track = make("ppdtrack", "track");
  GstElement *events = make("ppdevents", "events");
  r.sink = make("ppddiarysink", "diary");
  for (GstElement *e : {r.entry_queue, convert, format, odometry, mid_queue, detect, tail_queue, track, events, r.sink})
    if (!e) return false;

  if (r.src.live || o.realtime) {
    // Bounded in frames only; when the chain is behind, the oldest go first.
    g_object_set(r.entry_queue, "max-size-buffers", guint(o.queue_frames), "max-size-bytes", 0u, "max-size-time",
                 guint64(0), nullptr);
    gst_util_set_object_arg(G_OBJECT(r.entry_queue), "leaky", "downstream");
  }
  // A thread of its own for odometry and one for the rest, one frame apart
  // (every frame more here is a frame more of latency when the detector is
  // the slow one). Live, it is leaky too: the odometry measures every frame
  // it can (at a few frames a second the steps are too long to match, and
  // speeds fall apart), and only the detector's side drops to its own pace;
  // the frames that go on carry the ego motion measured at the full rate.
  g_object_set(mid_queue, "max-size-buffers", 1u, "max-size-bytes", 0u, "max-size-time", guint64(0), nullptr);
  if (r.src.live || o.realtime) gst_util_set_object_arg(G_OBJECT(mid_queue), "leaky", "downstream");
  // And one for tracking, events and the diary, off the detector's thread:
  // on two cores the tail runs while the detector works on the next frame
  // (1280x720 with HOG: 28.5 -> 29.6 fps, the mean of five interleaved
  // pairs of runs, 4 of 5 faster; docs/pipelines.md). Never leaky: a
  // frame dropped here would have cost its detection for nothing.
  g_object_set(tail_queue, "max-size-buffers", 1u, "max-size-bytes", 0u, "max-size-time", guint64(0), nullptr);

  GstCaps *i420 = gst_caps_from_string("video/x-raw,format=I420");
  g_object_set(format, "caps", i420, nullptr);
  gst_caps_unref(i420);

  std::string calibration = o.calibration;
  double height = o.camera_height;
  if (r.src.kind == SourceKind::Kitti && !o.no_calibration) {
    if (calibration.empty() && o.fx <= 0) calibration = r.src.kitti_calib;
    if (height <= 0) height = 1.65;  // KITTI's camera
  }
  setDouble(odometry, "fx", o.fx);
  setDouble(odometry, "fy", o.fy);
  setDouble(odometry, "cx", o.cx);
  setDouble(odometry, "cy", o.cy);
  setDouble(odometry, "camera-height", height);
  if (!std::isnan(o.camera_pitch)) g_object_set(odometry, "camera-pitch", o.camera_pitch, nullptr);
  if (!calibration.empty()) g_object_set(odometry, "calibration", calibration.c_str(), nullptr);
  if (!o.ground_calibration.empty())
    g_object_set(odometry, "ground-calibration", o.ground_calibration.c_str(), nullptr);

  gst_util_set_object_arg(G_OBJECT(detect), "detector", o.detector.c_str());
  if (!o.model.empty()) g_object_set(detect, "model", o.model.c_str(), nullptr);
  // No detector on every frame is real time at 720p on two cores
  // (docs/pipelines.md): auto unless told, at least every second frame (the
  // element's max-interval default). The scripts' same recipe:
  // pipelines/detectors.sh.
  const int interval = o.detect_interval >= 0 ? o.detect_interval : 0;
  const int max_interval = o.detect_max_interval;
  g_object_set(detect, "interval", guint(interval), nullptr);
  if (max_interval > 0) g_object_set(detect, "max-interval", guint(max_interval), nullptr);
  if (o.model_input_size >= 0) g_object_set(detect, "model-input-size", guint(o.model_input_size), nullptr);
  if (o.detect_threads >= -1) g_object_set(detect, "threads", o.detect_threads, nullptr);
  // The DNN scores road users lower than HOG does (docs/tracking.md): tracks
  // start from 0.3, as in the main job.
  if (o.detector == "dnn") g_object_set(track, "birth-score", 0.3, nullptr);
  if (!o.events_model.empty()) g_object_set(events, "model", o.events_model.c_str(), nullptr);

  g_object_set(r.sink, "location", o.diary.c_str(), nullptr);
  if (!o.no_clips) {
    std::string clips = o.clips;
    if (clips.empty()) {
      gchar *dir = g_path_get_dirname(o.diary.c_str());
      gchar *path = g_build_filename(dir, "clips", nullptr);
      clips = path;
      g_free(path);
      g_free(dir);
    }
    g_object_set(r.sink, "clip-folder", clips.c_str(), nullptr);
  }

  for (GstElement *e : {r.entry_queue, convert, format, odometry, mid_queue, detect, tail_queue, track, events})
    chain.push_back(e);
  if (!o.metas.empty()) {
    GstElement *dump = make("ppdmetadump", "metas");
    if (!dump) return false;
    g_object_set(dump, "location", o.metas.c_str(), nullptr);
    chain.push_back(dump);
  }
  chain.push_back(r.sink);
  for (GstElement *e : chain) gst_bin_add(bin, e);
  for (std::size_t i = 0; i + 1 < chain.size(); i++)
    if (!gst_element_link(chain[i], chain[i + 1])) {
      std::fprintf(stderr, "ppd-record: cannot link %s to %s\n", GST_ELEMENT_NAME(chain[i]),
                   GST_ELEMENT_NAME(chain[i + 1]));
      return false;
    }
  r.head = chain.front();
  if (decoded && !gst_element_link(decoded, r.head)) {
    std::fprintf(stderr, "ppd-record: cannot link the decoder to the chain\n");
    return false;
  }

  countQueue(r.entry_queue, r.entry_count);
  countQueue(mid_queue, r.mid_count);
  gst_segment_init(&r.sink_segment, GST_FORMAT_UNDEFINED);
  GstPad *pad = gst_element_get_static_pad(r.sink, "sink");
  gst_pad_add_probe(pad, GstPadProbeType(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM), atSink, &r,
                    nullptr);
  gst_object_unref(pad);
  return true;
}

void printSummary(Recorder &r, gint64 drive_id) {
  const double wall = double(g_get_monotonic_time() - r.start_us) / G_USEC_PER_SEC;
  const guint64 frames = r.frames;
  std::string types;
  for (const auto &[type, n] : r.per_type) types += (types.empty() ? " (" : ", ") + std::to_string(n) + " " + type;
  if (!types.empty()) types += ")";
  std::fprintf(stderr,
               "%srecorded %" G_GUINT64_FORMAT " frames, stream %s, in %.1f s (%.1f fps); %zu events%s%s\n",
               r.tty ? "\r\033[K" : "", frames, clockString(r.stream_time).c_str(), wall,
               wall > 0 ? double(frames) / wall : 0.0, r.events.size(), types.c_str(),
               r.gaps ? ("; " + std::to_string(r.gaps) + (r.gaps == 1 ? " gap" : " gaps")).c_str() : "");
  if (r.detections > 0)
    std::fprintf(stderr, "detector: %" G_GUINT64_FORMAT " of %" G_GUINT64_FORMAT " frames (every %.2f)\n",
                 r.detections, r.detect_frames, double(r.detect_frames) / double(r.detections));
  gchar *clips = nullptr;
  g_object_get(r.sink, "clip-folder", &clips, nullptr);
  if (drive_id > 0)
    std::fprintf(stderr, "diary: %s (drive %" G_GINT64_FORMAT ")%s%s\n", r.opt.diary.c_str(), drive_id,
                 clips && *clips ? ", clips in " : "", clips && *clips ? clips : "");
  else
    std::fprintf(stderr, "diary: %s (no drive recorded)\n", r.opt.diary.c_str());
  g_free(clips);
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  GST_DEBUG_CATEGORY_INIT(ppd_record_debug, "ppd-record", 0, "the ppd-record application");
  Recorder r;
  if (!parseArgs(argc, argv, r.opt)) return 2;
  if (!classifySource(r.opt, r.src)) return 1;
  if (r.opt.realtime) r.src.live = true;
  r.tty = isatty(STDERR_FILENO) && !r.opt.quiet;
  {
    // The sink creates the diary, not its folder; a recorder that saves
    // nothing is worth stopping for before the drive starts.
    gchar *dir = g_path_get_dirname(r.opt.diary.c_str());
    const int rc = g_mkdir_with_parents(dir, 0755);
    if (rc != 0) std::fprintf(stderr, "ppd-record: cannot create %s: %s\n", dir, g_strerror(errno));
    g_free(dir);
    if (rc != 0) return 1;
  }
  if (!build(r)) {
    if (r.pipeline) gst_object_unref(r.pipeline);
    return 1;
  }

  r.loop = g_main_loop_new(nullptr, FALSE);
  GstBus *bus = gst_element_get_bus(r.pipeline);
  gst_bus_add_watch(bus, onBus, &r);
  g_unix_signal_add(SIGINT, onSignal, &r);
  g_unix_signal_add(SIGTERM, onSignal, &r);

  r.start_us = r.tick_us = g_get_monotonic_time();
  if (gst_element_set_state(r.pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    // The reason is on the bus, unless the element gave none.
    GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
    if (msg) {
      onBus(bus, msg, &r);
      gst_message_unref(msg);
    } else {
      std::fprintf(stderr, "ppd-record: the pipeline could not start\n");
    }
    r.exit_status = 1;
  } else {
    if (!r.opt.quiet) r.progress_id = g_timeout_add_seconds(1, onProgress, &r);
    g_main_loop_run(r.loop);
  }
  if (r.progress_id) g_source_remove(r.progress_id);

  gint64 drive_id = 0;
  g_object_get(r.sink, "drive-id", &drive_id, nullptr);
  gst_element_set_state(r.pipeline, GST_STATE_NULL);
  while (GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_WARNING)) {
    onBus(bus, msg, &r);
    gst_message_unref(msg);
  }
  if (!r.opt.quiet) printSummary(r, drive_id);
  if (!r.opt.save_calibration.empty() && !saveCalibration(r) && r.exit_status == 0) r.exit_status = 1;
  if (r.camera) gst_structure_free(r.camera);
  gst_bus_remove_watch(bus);
  gst_object_unref(bus);
  gst_object_unref(r.pipeline);
  g_main_loop_unref(r.loop);
  return r.exit_status;
}
