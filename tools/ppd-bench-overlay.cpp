// ppd-bench-overlay: what ppdoverlay costs per frame, per video format, on
// one core.
//
//   ppd-bench-overlay [FRAMES=300] [TRACKS=20] [WIDTH=1280] [HEIGHT=720]
//
// Each format's frames go through the element in a GstHarness, in this
// thread: TRACKS tracks (half cars, half pedestrians) drifting across the
// frame with trails of the default length, the ego motion (speed and
// acceleration changing every frame, so the HUD's text changes too), and an
// event on show from the first frame; everything drawn (the defaults).
// Times are CPU time of the thread (tools/cpu_clock.hpp), so busy
// neighbours on a shared machine do not count; the metas are written
// between timed pushes. "harness" is the same loop through `identity`, the
// cost of the push and pull themselves, already subtracted from the
// overlay's figure. Finds the plugin through GST_PLUGIN_PATH, else in the
// build folder it was built in.
#include "cpu_clock.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace {

struct Config {
  int frames = 300, tracks = 20, width = 1280, height = 720;
};

// Moves the tracks and the ego motion on to frame `f`.
void setMetas(GstBuffer* b, const Config& c, int f) {
  PpdEgoMotionMeta* ego = ppd_buffer_get_ego_motion_meta(b);
  if (!ego) ego = ppd_buffer_add_ego_motion_meta(b);
  ego->valid = TRUE;
  ego->speed = 12 + 4 * std::sin(f * 0.05);
  ego->accel_long = 3 * std::cos(f * 0.05);
  ego->z = f * 0.4;
  ego->x = 3 * std::sin(f * 0.01);
  ego->yaw = 0.1 * std::sin(f * 0.01);
  PpdTracksMeta* tm = ppd_buffer_get_tracks_meta(b);
  if (!tm) {
    tm = ppd_buffer_add_tracks_meta(b);
    for (int i = 0; i < c.tracks; i++) {
      PpdTrack t;
      ppd_track_init(&t);
      t.id = 100 + i;
      t.state = PPD_TRACK_STATE_CONFIRMED;
      t.object_class = i % 2 ? PPD_OBJECT_CLASS_PEDESTRIAN : PPD_OBJECT_CLASS_VEHICLE;
      t.vehicle_type = i % 2 ? PPD_VEHICLE_TYPE_NONE : PPD_VEHICLE_TYPE_CAR;
      ppd_tracks_meta_add_track(tm, &t);
    }
  }
  for (int i = 0; i < c.tracks; i++) {
    PpdTrack& t = tm->tracks[i];
    const double phase = f * 0.02 + i;
    t.w = c.height / (i % 2 ? 10 : 6);
    t.h = i % 2 ? 2 * t.w : t.w * 3 / 4;
    t.x = int((0.5 + 0.45 * std::sin(phase)) * (c.width - t.w));
    t.y = int(c.height * 0.45 + (i % 5) * c.height * 0.08) - t.h / 2;
    t.ego_x = -8 + 0.8 * i;
    t.ego_z = 5 + 2.0 * i;
  }
  if (f == 0) {
    PpdEventMeta* em = ppd_buffer_add_event_meta(b);
    PpdEvent e;
    ppd_event_init(&e);
    e.id = 1;
    ppd_event_set_event_type_name(&e, "sudden-stop-pedestrian");
    e.cause = PPD_OBJECT_CLASS_PEDESTRIAN;
    e.confidence = 0.9;
    ppd_event_meta_add_event(em, &e);
  }
  GST_BUFFER_PTS(b) = GstClockTime(f) * GST_SECOND / 30;
}

// CPU ms per frame of `element` on `format` frames.
double run(const char* element, const char* format, const Config& c) {
  GstHarness* h = gst_harness_new(element);
  char caps[256];
  std::snprintf(caps, sizeof caps, "video/x-raw,format=%s,width=%d,height=%d,framerate=30/1", format, c.width,
                c.height);
  gst_harness_set_src_caps_str(h, caps);
  GstVideoInfo info;
  GstCaps* cp = gst_caps_from_string(caps);
  gst_video_info_from_caps(&info, cp);
  gst_caps_unref(cp);
  GstBuffer* b = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  gst_buffer_memset(b, 0, 96, GST_VIDEO_INFO_SIZE(&info));
  double ms = 0;
  for (int f = 0; f < c.frames; f++) {
    setMetas(b, c, f);
    const double t0 = ppd::bench::threadCpuMs();
    b = gst_harness_push_and_pull(h, b);  // the same buffer back: writable, drawn in place
    ms += ppd::bench::threadCpuMs() - t0;
    if (!b) {
      std::fprintf(stderr, "ppd-bench-overlay: %s on %s gave no buffer\n", element, format);
      std::exit(1);
    }
  }
  gst_buffer_unref(b);
  gst_harness_teardown(h);
  return ms / c.frames;
}

}  // namespace

int main(int argc, char** argv) {
  if (!g_getenv("GST_PLUGIN_PATH")) g_setenv("GST_PLUGIN_PATH", PPD_PLUGIN_BUILD_DIR, TRUE);
  gst_init(&argc, &argv);
  Config c;
  if (argc > 1) c.frames = std::max(1, std::atoi(argv[1]));
  if (argc > 2) c.tracks = std::max(0, std::atoi(argv[2]));
  if (argc > 3) c.width = std::max(64, std::atoi(argv[3]));
  if (argc > 4) c.height = std::max(64, std::atoi(argv[4]));
  if (!gst_element_factory_find("ppdoverlay")) {
    std::fprintf(stderr, "ppd-bench-overlay: no ppdoverlay (set GST_PLUGIN_PATH to build/plugins)\n");
    return 1;
  }
  std::printf("ppdoverlay, %dx%d, %d tracks, HUD, map, trails, one event banner; %d frames a format\n", c.width,
              c.height, c.tracks, c.frames);
  std::printf("%-6s %10s %12s\n", "format", "ms/frame", "harness ms");
  double worst = 0;
  for (const char* format : {"I420", "NV12", "YUY2", "RGBA", "BGRx", "BGRA", "RGBx", "RGB", "BGR"}) {
    const double base = run("identity", format, c);
    const double ms = run("ppdoverlay", format, c) - base;
    worst = std::max(worst, ms);
    std::printf("%-6s %10.3f %12.3f\n", format, ms, base);
    std::fflush(stdout);
  }
  std::printf("worst %.3f ms/frame (target < 3)\n", worst);
  gst_deinit();
  return 0;
}
