// ppdoverlay: buffers with known metas through the element in I420, NV12,
// RGBA and BGRx (and the other layouts): every box outline drawn, pixels
// far from any drawing left as they were; what the properties switch off
// is not drawn; the properties' ranges and defaults.
#include "meta_samples.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

using ppd::test::confirmedTrack;

namespace {

constexpr int kW = 640, kH = 480;

struct TestBox {
  int x, y, w, h;
};
const TestBox kBoxes[] = {{100, 200, 120, 90}, {400, 250, 80, 120}};

// Fills every colour component of the frame with `value` (mid grey for
// RGB; for YUV a grey luma, neutral chroma).
GstBuffer* greyBuffer(const GstVideoInfo& info) {
  GstBuffer* b = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  GstVideoFrame f;
  EXPECT_TRUE(gst_video_frame_map(&f, &info, b, GST_MAP_WRITE));
  for (guint c = 0; c < GST_VIDEO_FRAME_N_COMPONENTS(&f); c++) {
    const int w = GST_VIDEO_FRAME_COMP_WIDTH(&f, c), h = GST_VIDEO_FRAME_COMP_HEIGHT(&f, c);
    const int ps = GST_VIDEO_FRAME_COMP_PSTRIDE(&f, c), st = GST_VIDEO_FRAME_COMP_STRIDE(&f, c);
    guint8* d = GST_VIDEO_FRAME_COMP_DATA(&f, c);
    const guint8 v = GST_VIDEO_INFO_IS_YUV(&info) && c > 0 ? 128 : (c == 3 ? 255 : 110);
    for (int y = 0; y < h; y++)
      for (int x = 0; x < w; x++) d[y * st + x * ps] = v;
  }
  gst_video_frame_unmap(&f);
  return b;
}

void addMetas(GstBuffer* b) {
  PpdEgoMotionMeta* ego = ppd_buffer_add_ego_motion_meta(b);
  ego->valid = TRUE;
  ego->speed = 13.9;
  ego->accel_long = 1.5;
  PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
  for (guint i = 0; i < G_N_ELEMENTS(kBoxes); i++) {
    PpdTrack t = confirmedTrack(40 + i, i ? PPD_OBJECT_CLASS_PEDESTRIAN : PPD_OBJECT_CLASS_VEHICLE);
    t.vehicle_type = i ? PPD_VEHICLE_TYPE_NONE : PPD_VEHICLE_TYPE_CAR;
    t.x = kBoxes[i].x;
    t.y = kBoxes[i].y;
    t.w = kBoxes[i].w;
    t.h = kBoxes[i].h;
    t.ego_x = i ? 2.0 : -1.0;
    t.ego_z = 12.0 + 6 * i;
    ppd_tracks_meta_add_track(tm, &t);
  }
  PpdEventMeta* em = ppd_buffer_add_event_meta(b);
  PpdEvent e;
  ppd_event_init(&e);
  e.id = 9;
  ppd_event_set_event_type_name(&e, "sudden-stop-pedestrian");
  e.cause = PPD_OBJECT_CLASS_PEDESTRIAN;
  e.confidence = 0.91;
  ppd_event_meta_add_event(em, &e);
}

// The frame's component values at (x, y), every component.
std::vector<int> pixel(GstVideoFrame* f, int x, int y) {
  std::vector<int> v;
  for (guint c = 0; c < GST_VIDEO_FRAME_N_COMPONENTS(f); c++) {
    const int cx = GST_VIDEO_FORMAT_INFO_SCALE_WIDTH(f->info.finfo, c, x);
    const int cy = GST_VIDEO_FORMAT_INFO_SCALE_HEIGHT(f->info.finfo, c, y);
    v.push_back(GST_VIDEO_FRAME_COMP_DATA(f, c)[cy * GST_VIDEO_FRAME_COMP_STRIDE(f, c) +
                                                 cx * GST_VIDEO_FRAME_COMP_PSTRIDE(f, c)]);
  }
  return v;
}

struct Overlaid {
  GstBuffer* in = nullptr;
  GstBuffer* out = nullptr;
  GstVideoInfo info;
  ~Overlaid() {
    if (in) gst_buffer_unref(in);
    if (out) gst_buffer_unref(out);
  }
};

// Pushes one grey frame with the metas through `launch` in `format`.
void overlay(const std::string& format, const std::string& launch, Overlaid& r) {
  GstHarness* h = gst_harness_new_parse(launch.c_str());
  const std::string caps = "video/x-raw,format=" + format + ",width=" + std::to_string(kW) +
                           ",height=" + std::to_string(kH) + ",framerate=30/1";
  gst_harness_set_src_caps_str(h, caps.c_str());
  GstCaps* c = gst_caps_from_string(caps.c_str());
  ASSERT_TRUE(gst_video_info_from_caps(&r.info, c));
  gst_caps_unref(c);
  r.in = greyBuffer(r.info);
  GstBuffer* b = gst_buffer_copy(r.in);
  GST_BUFFER_PTS(b) = 0;
  addMetas(b);
  r.out = gst_harness_push_and_pull(h, b);
  gst_harness_teardown(h);
  ASSERT_NE(r.out, nullptr);
}

// A harness of `launch` taking `format` frames of w x h; their layout in `info`.
GstHarness* harness(const char* launch, GstVideoFormat format, int w, int h, GstVideoInfo& info) {
  GstHarness* hr = gst_harness_new_parse(launch);
  gst_video_info_set_format(&info, format, guint(w), guint(h));
  GST_VIDEO_INFO_FPS_N(&info) = 30;
  GstCaps* caps = gst_video_info_to_caps(&info);
  gst_harness_set_src_caps(hr, caps);
  return hr;
}

class PpdOverlayFormats : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(PpdOverlayFormats, BoxOutlinesDrawnFarPixelsUntouched) {
  Overlaid r;
  overlay(GetParam(), "ppdoverlay", r);
  if (HasFailure()) return;
  GstVideoFrame a, b;
  ASSERT_TRUE(gst_video_frame_map(&a, &r.info, r.in, GST_MAP_READ));
  ASSERT_TRUE(gst_video_frame_map(&b, &r.info, r.out, GST_MAP_READ));
  for (const TestBox& t : kBoxes) {
    // Middle of each side, and the corners.
    const int pts[][2] = {{t.x + t.w / 2, t.y}, {t.x + t.w / 2, t.y + t.h - 1}, {t.x, t.y + t.h / 2},
                          {t.x + t.w - 1, t.y + t.h / 2}, {t.x, t.y + t.h - 1}, {t.x + t.w - 1, t.y + t.h - 1}};
    for (const auto& p : pts)
      EXPECT_NE(pixel(&a, p[0], p[1]), pixel(&b, p[0], p[1])) << GetParam() << " outline at " << p[0] << "," << p[1];
    // The inside of the box is the picture.
    EXPECT_EQ(pixel(&a, t.x + t.w / 2, t.y + t.h / 2), pixel(&b, t.x + t.w / 2, t.y + t.h / 2)) << GetParam();
  }
  // Far from every box, the HUD (top left), the map (top right) and the
  // banner (bottom centre): every pixel as it was.
  const int far[][4] = {{250, 150, 130, 40}, {10, 330, 80, 100}, {520, 300, 110, 60}};
  int changed = 0;
  for (const auto& f : far)
    for (int y = f[1]; y < f[1] + f[3]; y++)
      for (int x = f[0]; x < f[0] + f[2]; x++) changed += pixel(&a, x, y) != pixel(&b, x, y);
  EXPECT_EQ(changed, 0) << GetParam();
  // The HUD, the map and the banner are there.
  EXPECT_NE(pixel(&a, 20, 20), pixel(&b, 20, 20)) << GetParam() << " HUD";
  EXPECT_NE(pixel(&a, kW - 20, 20), pixel(&b, kW - 20, 20)) << GetParam() << " map";
  EXPECT_NE(pixel(&a, kW / 2, kH - 14), pixel(&b, kW / 2, kH - 14)) << GetParam() << " banner";
  gst_video_frame_unmap(&a);
  gst_video_frame_unmap(&b);
}

INSTANTIATE_TEST_SUITE_P(Formats, PpdOverlayFormats,
                         ::testing::Values("I420", "NV12", "RGBA", "BGRx", "BGRA", "RGBx", "RGB", "BGR", "YUY2",
                                           "UYVY", "Y444", "GRAY8"));

TEST(PpdOverlay, SwitchedOffPartsAreNotDrawn) {
  Overlaid r;
  overlay("I420", "ppdoverlay draw-boxes=false draw-hud=false draw-map=false draw-events=false", r);
  if (HasFailure()) return;
  GstMapInfo a, b;
  gst_buffer_map(r.in, &a, GST_MAP_READ);
  gst_buffer_map(r.out, &b, GST_MAP_READ);
  ASSERT_EQ(a.size, b.size);
  EXPECT_EQ(memcmp(a.data, b.data, a.size), 0) << "one frame has no trail and everything else is off";
  gst_buffer_unmap(r.in, &a);
  gst_buffer_unmap(r.out, &b);
}

TEST(PpdOverlay, BuffersWithoutMetasPassUnchanged) {
  GstVideoInfo info;
  GstHarness* h = harness("ppdoverlay", GST_VIDEO_FORMAT_NV12, 64, 48, info);
  GstBuffer* in = greyBuffer(info);
  GstBuffer* out = gst_harness_push_and_pull(h, gst_buffer_ref(in));
  ASSERT_NE(out, nullptr);
  GstMapInfo a, b;
  gst_buffer_map(in, &a, GST_MAP_READ);
  gst_buffer_map(out, &b, GST_MAP_READ);
  EXPECT_EQ(memcmp(a.data, b.data, a.size), 0);
  gst_buffer_unmap(in, &a);
  gst_buffer_unmap(out, &b);
  gst_buffer_unref(in);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
}

TEST(PpdOverlay, BoxesOutsideTheFrameAreCutNotACrash) {
  GstVideoInfo info;
  GstHarness* h = harness("ppdoverlay", GST_VIDEO_FORMAT_I420, 64, 48, info);
  GstBuffer* b = greyBuffer(info);
  PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
  const int boxes[][4] = {{-1000, -1000, 5000, 5000}, {60, 40, 100, 100}, {-50, 20, 10, 10}, {10, 10, -5, -5},
                          {G_MININT / 2, 0, G_MAXINT / 2, 10}, {G_MAXINT, G_MAXINT, G_MAXINT, G_MAXINT},
                          {G_MININT, G_MININT, G_MAXINT, G_MAXINT}};
  for (const auto& x : boxes) {
    PpdTrack t = confirmedTrack(G_MAXUINT64, (PpdObjectClass) 77);  // not a class: drawn as an object
    t.x = x[0];
    t.y = x[1];
    t.w = x[2];
    t.h = x[3];
    ppd_tracks_meta_add_track(tm, &t);
  }
  PpdEgoMotionMeta* ego = ppd_buffer_add_ego_motion_meta(b);
  ego->speed = NAN;
  ego->x = INFINITY;
  ego->yaw = NAN;
  GstBuffer* out = gst_harness_push_and_pull(h, b);
  ASSERT_NE(out, nullptr);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
}

// Trails appear once a track has been seen on two frames.
TEST(PpdOverlay, TrailsFollowATrackOverFrames) {
  GstVideoInfo info;
  GstHarness* h = harness("ppdoverlay draw-boxes=false draw-hud=false draw-map=false", GST_VIDEO_FORMAT_BGRx, 320,
                          240, info);
  GstBuffer* last = nullptr;
  for (int f = 0; f < 10; f++) {
    GstBuffer* b = greyBuffer(info);
    GST_BUFFER_PTS(b) = f * GST_SECOND / 30;
    PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
    PpdTrack t = confirmedTrack(5, PPD_OBJECT_CLASS_PEDESTRIAN);
    t.x = 50 + 10 * f;
    t.y = 100;
    t.w = 20;
    t.h = 40;
    ppd_tracks_meta_add_track(tm, &t);
    if (last) gst_buffer_unref(last);
    last = gst_harness_push_and_pull(h, b);
    ASSERT_NE(last, nullptr);
  }
  GstVideoFrame fr;
  ASSERT_TRUE(gst_video_frame_map(&fr, &info, last, GST_MAP_READ));
  // The foot points went from x 60 to 150 at y 140.
  const std::vector<int> grey = pixel(&fr, 10, 10);
  EXPECT_NE(pixel(&fr, 100, 140), grey);
  EXPECT_EQ(pixel(&fr, 100, 120), grey);
  gst_video_frame_unmap(&fr);
  gst_buffer_unref(last);
  gst_harness_teardown(h);
}

TEST(PpdOverlay, PropertiesHaveTheirRangesAndDefaults) {
  GstElement* e = gst_element_factory_make("ppdoverlay", nullptr);
  ASSERT_NE(e, nullptr);
  GObjectClass* k = G_OBJECT_GET_CLASS(e);
  for (const char* name : {"draw-boxes", "draw-trails", "draw-hud", "draw-map", "draw-events"}) {
    GParamSpec* p = g_object_class_find_property(k, name);
    ASSERT_NE(p, nullptr) << name;
    ASSERT_TRUE(G_IS_PARAM_SPEC_BOOLEAN(p));
    EXPECT_TRUE(G_PARAM_SPEC_BOOLEAN(p)->default_value) << name;
    gboolean v = FALSE;
    g_object_get(e, name, &v, nullptr);
    EXPECT_TRUE(v) << name;
  }
  GParamSpecUInt* tl = G_PARAM_SPEC_UINT(g_object_class_find_property(k, "trail-length"));
  EXPECT_EQ(tl->minimum, 1u);
  EXPECT_EQ(tl->maximum, 300u);
  EXPECT_EQ(tl->default_value, 30u);
  for (auto [name, lo, hi, def] : {std::tuple{"event-hold", 0.1, 600.0, 5.0}, {"map-range", 5.0, 2000.0, 50.0},
                                   {"scale", 0.25, 4.0, 1.0}}) {
    GParamSpecDouble* d = G_PARAM_SPEC_DOUBLE(g_object_class_find_property(k, name));
    ASSERT_NE(d, nullptr) << name;
    EXPECT_DOUBLE_EQ(d->minimum, lo) << name;
    EXPECT_DOUBLE_EQ(d->maximum, hi) << name;
    EXPECT_DOUBLE_EQ(d->default_value, def) << name;
  }
  guint len = 0;
  g_object_set(e, "trail-length", 120u, "draw-map", FALSE, nullptr);
  gboolean map = TRUE;
  g_object_get(e, "trail-length", &len, "draw-map", &map, nullptr);
  EXPECT_EQ(len, 120u);
  EXPECT_FALSE(map);
  gst_object_unref(e);
}

// The formats videoconvert offers are taken as they are: nothing forces a
// conversion before the overlay.
TEST(PpdOverlay, NegotiatesTheUpstreamFormatUnconverted) {
  for (const char* format : {"I420", "NV12", "RGBA", "BGRx", "YUY2", "RGB"}) {
    GstElement* e = gst_element_factory_make("ppdoverlay", nullptr);
    GstPad* sink = gst_element_get_static_pad(e, "sink");
    GstCaps* caps = gst_caps_from_string(
        (std::string("video/x-raw,format=") + format + ",width=1280,height=720,framerate=30/1").c_str());
    EXPECT_TRUE(gst_pad_query_accept_caps(sink, caps)) << format;
    gst_caps_unref(caps);
    gst_object_unref(sink);
    gst_object_unref(e);
  }
}
