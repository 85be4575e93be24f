// ppd-soak-clips: ppdeventclips' memory over a long drive, run as fast as
// the machine goes.
//
//   ppd-soak-clips [--hours 10] [--fps 10] [--width 160] [--height 120]
//                  [--event-every 180] [--folder DIR] [--keep]
//
// videotestsrc (a moving ball, not live) feeds ppdeventclips; every
// --event-every seconds of stream time a frame carries a PpdEventMeta for a
// 2 s event that ended a second before (every third one with a second event
// close behind, to exercise shared clips). The process's resident memory is
// printed at start, once the ring is full and the first clip written (the
// warm-up), every stream hour and at the end; the growth after warm-up is
// what must stay flat. Clips go to a temporary folder, removed at the end
// unless --keep. Needs GST_PLUGIN_PATH to find the ppd plugin.
#include <ppd/ppdmeta.h>

#include <gst/gst.h>

#include <glib/gstdio.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace {

struct Options {
  double hours = 10;
  int fps = 10;
  int width = 160, height = 120;
  double event_every = 180;
  std::string folder;
  bool keep = false;
};

// Resident set size of this process, kB (Linux /proc).
long rssKb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

struct Injector {
  GstClockTime every;
  GstClockTime next;
  guint64 next_id = 1;
  std::atomic<guint64> position{0};  // stream time of the last frame, ns
};

// Puts an event on the first frame at or after each multiple of `every`.
GstPadProbeReturn inject(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* in = static_cast<Injector*>(data);
  GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
  const GstClockTime t = GST_BUFFER_PTS(b);
  in->position = t;
  if (t < in->next) return GST_PAD_PROBE_OK;
  in->next += in->every;
  b = gst_buffer_make_writable(b);
  GST_PAD_PROBE_INFO_DATA(info) = b;
  PpdEventMeta* meta = ppd_buffer_add_event_meta(b);
  const int group = int(in->next_id % 3 == 0 ? 2 : 1);
  for (int k = 0; k < group; k++) {
    PpdEvent e;
    ppd_event_init(&e);
    e.id = in->next_id++;
    ppd_event_set_event_type_name(&e, "soak");
    e.complete = TRUE;
    // The second of a group ends just before this frame; the first 4 s earlier.
    const GstClockTime end = t - GST_SECOND - GstClockTime(group - 1 - k) * 4 * GST_SECOND;
    e.start_running_time = end - 2 * GST_SECOND;
    e.end_running_time = end;
    e.start_stream_time = e.start_running_time;
    e.end_stream_time = e.end_running_time;
    ppd_event_meta_add_event(meta, &e);
  }
  return GST_PAD_PROBE_OK;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--keep") {
      o.keep = true;
      continue;
    }
    if (!(v = value())) return false;
    if (a == "--hours") o.hours = std::atof(v);
    else if (a == "--fps") o.fps = std::atoi(v);
    else if (a == "--width") o.width = std::atoi(v);
    else if (a == "--height") o.height = std::atoi(v);
    else if (a == "--event-every") o.event_every = std::atof(v);
    else if (a == "--folder") o.folder = v;
    else return false;
  }
  return o.hours > 0 && o.fps > 0 && o.width >= 16 && o.height >= 16 && o.event_every >= 20;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr, "usage: ppd-soak-clips [--hours H] [--fps N] [--width W] [--height H] "
                         "[--event-every S (>= 20)] [--folder DIR] [--keep]\n");
    return 2;
  }
  bool temporary = false;
  if (o.folder.empty()) {
    gchar* d = g_dir_make_tmp("ppd-soak-clips-XXXXXX", nullptr);
    o.folder = d;
    g_free(d);
    temporary = true;
  }
  const long frames = long(o.hours * 3600 * o.fps);
  gchar* desc = g_strdup_printf(
      "videotestsrc name=src num-buffers=%ld pattern=ball ! video/x-raw,format=I420,width=%d,height=%d,"
      "framerate=%d/1 ! ppdeventclips name=clips file-prefix=soak- folder=\"%s\"",
      frames, o.width, o.height, o.fps, o.folder.c_str());
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(desc, &err);
  g_free(desc);
  if (!pipeline) {
    std::fprintf(stderr, "ppd-soak-clips: %s (is GST_PLUGIN_PATH set to build/plugins?)\n", err->message);
    return 1;
  }
  Injector in;
  in.every = GstClockTime(o.event_every * GST_SECOND);
  in.next = in.every;
  GstElement* src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  GstPad* srcpad = gst_element_get_static_pad(src, "src");
  gst_pad_add_probe(srcpad, GST_PAD_PROBE_TYPE_BUFFER, inject, &in, nullptr);
  gst_object_unref(srcpad);
  gst_object_unref(src);
  GstElement* clips = gst_bin_get_by_name(GST_BIN(pipeline), "clips");
  double ring_duration = 0;
  g_object_get(clips, "ring-duration", &ring_duration, nullptr);

  const long rss_start = rssKb();
  std::printf("# %.2f h at %d fps, %dx%d, an event every %.0f s; clips in %s\n", o.hours, o.fps, o.width,
              o.height, o.event_every, o.folder.c_str());
  std::printf("%-12s %-10s %-9s %-8s %-10s %-9s\n", "stream_h", "wall_s", "rss_kB", "clips", "ring_kB",
              "ring_s");
  const gint64 wall0 = g_get_monotonic_time();
  auto line = [&](const char* tag) {
    GstStructure* st = nullptr;
    g_object_get(clips, "stats", &st, nullptr);
    guint64 written = 0, ring_bytes = 0, ring_span = 0;
    gst_structure_get_uint64(st, "clips-written", &written);
    gst_structure_get_uint64(st, "ring-bytes", &ring_bytes);
    gst_structure_get_uint64(st, "ring-span", &ring_span);
    gst_structure_free(st);
    const long rss = rssKb();
    std::printf("%-12.3f %-10.1f %-9ld %-8" G_GUINT64_FORMAT " %-10.1f %-9.1f %s\n", in.position / 3600e9,
                (g_get_monotonic_time() - wall0) / 1e6, rss, written, ring_bytes / 1024.0, ring_span / 1e9, tag);
    std::fflush(stdout);
    return rss;
  };
  line("start");
  gst_element_set_state(pipeline, GST_STATE_PLAYING);

  GstBus* bus = gst_element_get_bus(pipeline);
  long rss_warm = -1, rss_peak = 0;
  double next_hour = 1;
  bool ok = true, done = false;
  guint64 clip_bytes = 0, clip_files = 0;
  while (!done) {
    GstMessage* m = gst_bus_timed_pop(bus, GST_SECOND / 2);
    const double stream_s = in.position / 1e9;
    // Warm: the ring full and the first clip written (its muxer loaded).
    if (rss_warm < 0 && stream_s >= 2 * ring_duration && clip_files > 0) rss_warm = line("warm");
    if (stream_s / 3600 >= next_hour) {
      rss_peak = std::max(rss_peak, line("hour"));
      next_hour += 1;
    }
    if (!m) continue;
    switch (GST_MESSAGE_TYPE(m)) {
      case GST_MESSAGE_EOS:
        done = true;
        break;
      case GST_MESSAGE_ERROR:
      case GST_MESSAGE_WARNING: {
        GError* e = nullptr;
        gchar* dbg = nullptr;
        if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) gst_message_parse_error(m, &e, &dbg);
        else gst_message_parse_warning(m, &e, &dbg);
        std::fprintf(stderr, "%s: %s (%s)\n", GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR ? "error" : "warning",
                     e->message, dbg ? dbg : "");
        if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) ok = false, done = true;
        g_clear_error(&e);
        g_free(dbg);
        break;
      }
      case GST_MESSAGE_ELEMENT: {
        const GstStructure* s = gst_message_get_structure(m);
        if (gst_structure_has_name(s, "ppd-clip")) {
          guint64 bytes = 0;
          gst_structure_get_uint64(s, "bytes", &bytes);
          clip_bytes += bytes;
          clip_files++;
        }
        break;
      }
      default:
        break;
    }
    gst_message_unref(m);
  }
  const long rss_end = line("end");
  rss_peak = std::max(rss_peak, rss_end);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(bus);
  gst_object_unref(clips);
  gst_object_unref(pipeline);

  std::printf("# clips: %" G_GUINT64_FORMAT " files, %.1f MB\n", clip_files, clip_bytes / 1e6);
  std::printf("# rss: start %ld kB, warm %ld kB, end %ld kB, peak %ld kB; growth after warm-up %+ld kB, "
              "since start %+ld kB\n",
              rss_start, rss_warm, rss_end, rss_peak, rss_warm >= 0 ? rss_end - rss_warm : 0L,
              rss_end - rss_start);
  if (temporary && !o.keep) {
    GDir* dir = g_dir_open(o.folder.c_str(), 0, nullptr);
    while (const gchar* name = dir ? g_dir_read_name(dir) : nullptr) {
      gchar* p = g_build_filename(o.folder.c_str(), name, nullptr);
      g_unlink(p);
      g_free(p);
    }
    if (dir) g_dir_close(dir);
    g_rmdir(o.folder.c_str());
  }
  return ok ? 0 : 1;
}
