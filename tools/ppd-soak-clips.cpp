// ppd-soak-clips: ppdeventclips' (or the whole ppddiarysink's) memory over
// a long drive, run as fast as the machine goes.
//
//   ppd-soak-clips [--hours 10] [--fps 10] [--width 160] [--height 120]
//                  [--event-every 180] [--folder DIR] [--keep] [--diary]
//
// videotestsrc (a moving ball, not live) feeds ppdeventclips; every
// --event-every seconds of stream time a frame carries a PpdEventMeta for a
// 2 s event that ended a second before (every third one with a second event
// close behind, to exercise shared clips). The process's resident memory is
// printed at start, once the ring is full and the first clip written (the
// warm-up), every stream hour and at the end; the growth after warm-up is
// what must stay flat. Clips go to a temporary folder, removed at the end
// unless --keep. Needs GST_PLUGIN_PATH to find the ppd plugin.
//
// --diary: the frames go to `ppddiarysink location=FOLDER/diary.db
// clip-folder=FOLDER/clips` instead, each with the ego motion of a generated
// drive (cruising at 8-22 m/s on a winding road, a 60 s stop every 10
// minutes) and the event's actor as a track: the sink's trajectory
// sampling, event rows, actor tracks and clips together. The database's size
// (with its WAL) is printed beside the memory.
#include <ppd/ppdmeta.h>

#include <gst/gst.h>

#include <glib/gstdio.h>

#include <atomic>
#include <cmath>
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
  bool diary = false;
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
  bool ego = false;                  // --diary: ego motion and tracks too
  double x = 0, z = 0, yaw = 0, last_t = -1;
};

// The generated drive's ego at stream time t: a 60 s stop every 10 minutes
// (braking and starting at 2 m/s²), otherwise a speed drifting between 8
// and 22 m/s, the heading swinging gently (a winding road).
void addEgo(Injector& in, GstBuffer* b, double t) {
  const double cycle = std::fmod(t, 600.0), stop_at = 500, stop_end = 560;
  const double cruise = 15 + 7 * std::sin(t / 97.0);
  double speed = cruise;
  if (cycle > stop_at - cruise / 2 && cycle < stop_at) speed = std::min(cruise, 2 * (stop_at - cycle));
  else if (cycle >= stop_at && cycle < stop_end) speed = 0;
  else if (cycle >= stop_end) speed = std::min(cruise, 2 * (cycle - stop_end));
  const double yaw_rate = speed > 0 ? 0.02 * std::sin(t / 23.0) : 0;
  if (in.last_t >= 0) {
    const double dt = t - in.last_t;
    in.yaw += yaw_rate * dt;
    in.x += speed * dt * std::sin(in.yaw);
    in.z += speed * dt * std::cos(in.yaw);
  }
  in.last_t = t;
  PpdEgoMotionMeta* ego = ppd_buffer_add_ego_motion_meta(b);
  ego->valid = TRUE;
  ego->x = in.x;
  ego->z = in.z;
  ego->yaw = in.yaw;
  ego->speed = speed;
  ego->yaw_rate = yaw_rate;
  // The actor of the latest event: a car 15 m ahead.
  PpdTracksMeta* tracks = ppd_buffer_add_tracks_meta(b);
  PpdTrack tr;
  ppd_track_init(&tr);
  tr.id = in.next_id;
  tr.object_class = PPD_OBJECT_CLASS_VEHICLE;
  tr.x = 70, tr.y = 50, tr.w = 20, tr.h = 16;
  tr.ego_z = 15;
  tr.world_x = in.x + 15 * std::sin(in.yaw);
  tr.world_z = in.z + 15 * std::cos(in.yaw);
  ppd_tracks_meta_add_track(tracks, &tr);
}

// Puts an event on the first frame at or after each multiple of `every`.
GstPadProbeReturn inject(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* in = static_cast<Injector*>(data);
  GstBuffer* b = GST_PAD_PROBE_INFO_BUFFER(info);
  const GstClockTime t = GST_BUFFER_PTS(b);
  in->position = t;
  if (in->ego) {
    b = gst_buffer_make_writable(b);
    GST_PAD_PROBE_INFO_DATA(info) = b;
    addEgo(*in, b, t / 1e9);
  }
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
    if (in->ego) {
      ppd_event_add_actor(&e, e.id);
      e.cause = PPD_OBJECT_CLASS_VEHICLE;
    }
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
    if (a == "--diary") {
      o.diary = true;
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
                         "[--event-every S (>= 20)] [--folder DIR] [--keep] [--diary]\n");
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
  const std::string db = o.folder + "/diary.db";
  const std::string clip_folder = o.diary ? o.folder + "/clips" : o.folder;
  const std::string sink = o.diary ? "ppddiarysink name=clips location=\"" + db + "\" clip-folder=\"" + clip_folder + "\""
                                   : "ppdeventclips name=clips file-prefix=soak- folder=\"" + o.folder + "\"";
  gchar* desc = g_strdup_printf(
      "videotestsrc name=src num-buffers=%ld pattern=ball ! video/x-raw,format=I420,width=%d,height=%d,"
      "framerate=%d/1 ! %s",
      frames, o.width, o.height, o.fps, sink.c_str());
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
  in.ego = o.diary;
  GstElement* src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  GstPad* srcpad = gst_element_get_static_pad(src, "src");
  gst_pad_add_probe(srcpad, GST_PAD_PROBE_TYPE_BUFFER, inject, &in, nullptr);
  gst_object_unref(srcpad);
  gst_object_unref(src);
  GstElement* clips = gst_bin_get_by_name(GST_BIN(pipeline), "clips");
  double ring_duration = 0;
  if (o.diary) {
    double pre = 0, post = 0;
    g_object_get(clips, "pre-roll", &pre, "post-roll", &post, nullptr);
    ring_duration = pre + post;
  } else g_object_get(clips, "ring-duration", &ring_duration, nullptr);
  auto dbKb = [&]() {
    GStatBuf st;
    double kb = 0;
    for (const char* suffix : {"", "-wal"})
      if (g_stat((db + suffix).c_str(), &st) == 0) kb += st.st_size / 1024.0;
    return kb;
  };

  const long rss_start = rssKb();
  std::printf("# %.2f h at %d fps, %dx%d, an event every %.0f s; clips in %s\n", o.hours, o.fps, o.width,
              o.height, o.event_every, o.folder.c_str());
  std::printf("%-12s %-10s %-9s %-8s %-10s %-9s %s\n", "stream_h", "wall_s", "rss_kB", "clips",
              o.diary ? "db_kB" : "ring_kB", o.diary ? "-" : "ring_s", "");
  const gint64 wall0 = g_get_monotonic_time();
  guint64 clip_bytes = 0, clip_files = 0;
  // The sink stores its clips without a message: count the folder's files.
  auto countClips = [&]() {
    if (!o.diary) return;
    clip_files = clip_bytes = 0;
    GDir* dir = g_dir_open(clip_folder.c_str(), 0, nullptr);
    while (const gchar* name = dir ? g_dir_read_name(dir) : nullptr) {
      gchar* p = g_build_filename(clip_folder.c_str(), name, nullptr);
      GStatBuf st;
      if (g_stat(p, &st) == 0) clip_files++, clip_bytes += guint64(st.st_size);
      g_free(p);
    }
    if (dir) g_dir_close(dir);
  };
  auto line = [&](const char* tag) {
    countClips();
    guint64 written = clip_files, ring_bytes = 0, ring_span = 0;
    if (!o.diary) {
      GstStructure* st = nullptr;
      g_object_get(clips, "stats", &st, nullptr);
      gst_structure_get_uint64(st, "clips-written", &written);
      gst_structure_get_uint64(st, "ring-bytes", &ring_bytes);
      gst_structure_get_uint64(st, "ring-span", &ring_span);
      gst_structure_free(st);
    }
    const long rss = rssKb();
    std::printf("%-12.3f %-10.1f %-9ld %-8" G_GUINT64_FORMAT " %-10.1f %-9.1f %s\n", in.position / 3600e9,
                (g_get_monotonic_time() - wall0) / 1e6, rss, written, o.diary ? dbKb() : ring_bytes / 1024.0,
                ring_span / 1e9, tag);
    std::fflush(stdout);
    return rss;
  };
  line("start");
  gst_element_set_state(pipeline, GST_STATE_PLAYING);

  GstBus* bus = gst_element_get_bus(pipeline);
  long rss_warm = -1, rss_peak = 0;
  double next_hour = 1;
  bool ok = true, done = false;
  while (!done) {
    GstMessage* m = gst_bus_timed_pop(bus, GST_SECOND / 2);
    const double stream_s = in.position / 1e9;
    if (rss_warm < 0) countClips();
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
        PpdClip clip;
        if (ppd_clip_from_structure(s, &clip)) {
          clip_bytes += clip.bytes;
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
  if (o.diary)
    std::printf("# diary: %.1f kB for %.2f h, %.2f MB per hour (clips apart)\n", dbKb(), o.hours,
                dbKb() / 1024.0 / o.hours);
  if (temporary && !o.keep) {
    auto empty = [](const std::string& folder) {
      GDir* dir = g_dir_open(folder.c_str(), 0, nullptr);
      while (const gchar* name = dir ? g_dir_read_name(dir) : nullptr) {
        gchar* p = g_build_filename(folder.c_str(), name, nullptr);
        g_unlink(p);
        g_free(p);
      }
      if (dir) g_dir_close(dir);
      g_rmdir(folder.c_str());
    };
    if (o.diary) empty(clip_folder);
    empty(o.folder);
  }
  return ok ? 0 : 1;
}
