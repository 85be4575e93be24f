// ppdodometry: a valid ego-motion meta on every buffer of a drive, right
// speeds on a rendered drive, and blank or frozen video handled calmly.
#include "pipeline.hpp"

#include "ppd/camera.hpp"
#include "ppd/odometry/kitti.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

struct Ego {
  bool valid;
  double speed, z;
  bool homography;
};

GstPadProbeReturn collect(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* out = static_cast<std::vector<Ego>*>(data);
  PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(GST_PAD_PROBE_INFO_BUFFER(info));
  out->push_back(m ? Ego{bool(m->valid), m->speed, m->z, ppd_ego_motion_meta_get_homography(m) != nullptr}
                   : Ego{false, -1, 0, false});
  return GST_PAD_PROBE_OK;
}

}  // namespace

TEST(PpdOdometry, EveryBufferOfARenderedDriveGetsAValidMeta) {
  // The cruise scenario at 12.5 m/s or less, 640x360 (fx from the 60 degree camera).
  GstElement* p = parseLaunch(
      "ppdsimsrc scenario=cruise seed=1 num-buffers=90 ! video/x-raw,format=I420,width=640,height=360 "
      "! ppdodometry name=odo fx=554.256 fy=554.256 camera-height=1.4 ! fakesink name=sink");
  ASSERT_NE(p, nullptr);
  std::vector<Ego> seen;
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, collect, &seen, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);
  PipelineResult r = runToEos(p, 120);
  gst_object_unref(p);
  ASSERT_TRUE(r.eos) << r.error;
  ASSERT_EQ(seen.size(), 90u);
  int valid = 0;
  double sum = 0;
  for (std::size_t i = 1; i < seen.size(); i++) {
    EXPECT_TRUE(seen[i].homography);
    valid += seen[i].valid;
    sum += seen[i].speed;
  }
  EXPECT_GE(valid, 85);
  // The scenario's ego cruises at a speed drawn from [11, 12.5] m/s.
  const double mean = sum / double(seen.size() - 1);
  EXPECT_GT(mean, 10.5);
  EXPECT_LT(mean, 13.2);
  EXPECT_GT(seen.back().z, 3 * 10.5 * 0.9);
}

TEST(PpdOdometry, BlackAndFrozenFramesWarnAndGiveInvalidMetas) {
  GstHarness* h = gst_harness_new("ppdodometry");
  GstBus* bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=320,height=240,framerate=10/1");
  for (int i = 0; i < 5; i++) {
    GstBuffer* in = gst_harness_create_buffer(h, 320 * 240);
    gst_buffer_memset(in, 0, 0, 320 * 240);  // black
    GST_BUFFER_PTS(in) = i * GST_SECOND / 10;
    GstBuffer* out = gst_harness_push_and_pull(h, in);
    ASSERT_NE(out, nullptr);
    PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(out);
    ASSERT_NE(m, nullptr);
    EXPECT_FALSE(m->valid);
    EXPECT_EQ(m->quality, 0.0);
    gst_buffer_unref(out);
  }
  // No calibration and no motion: warnings on the bus, never an error.
  int warnings = 0, errors = 0;
  while (GstMessage* msg = gst_bus_pop(bus)) {
    warnings += GST_MESSAGE_TYPE(msg) == GST_MESSAGE_WARNING;
    errors += GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR;
    gst_message_unref(msg);
  }
  EXPECT_GE(warnings, 2);
  EXPECT_EQ(errors, 0);
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  gst_harness_teardown(h);
}

TEST(PpdOdometry, RefusesFramesTooSmallAtNegotiation) {
  // 16x16 is below the element's caps: the link is refused, with a reason.
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(
      "videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=16,height=16 ! ppdodometry ! fakesink", &err);
  bool refused = err != nullptr;
  if (err) g_error_free(err);
  if (p) {
    PipelineResult r = runToEos(p, 20);
    refused |= !r.eos && !r.error.empty();
    gst_object_unref(p);
  }
  EXPECT_TRUE(refused);
}

TEST(PpdOdometry, UnusableCalibrationIsAnElementError) {
  expectPipelineError("videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=320,height=240 "
                      "! ppdodometry calibration=/no/such/calib.txt ! fakesink",
                      "calibration");
}

TEST(PpdOdometry, MeasuredGroundCalibrationReplacesTheModelHomography) {
  // A road measured on 1280x720 frames, used on 640x360 video: a pixel of the
  // small frame maps to the road point measured at twice its coordinates.
  const ppd::Intrinsics k = ppd::Intrinsics::fromHorizontalFov(1280, 720, 60.0);
  const ppd::GroundPlane road(k, {1.2, 0.05});
  const std::string file = tempPath("ground.yaml");
  ppd::odo::writeGroundCalibration(file, {road.imageToGroundMatrix(), {1280, 720}}, 0.0, 8);
  GstHarness* h = gst_harness_new_parse(("ppdodometry ground-calibration=" + file).c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=640,height=360,framerate=30/1");
  GstBuffer* out = gst_harness_push_and_pull(h, gst_buffer_new_wrapped(g_new0(guint8, 640 * 360), 640 * 360));
  ASSERT_NE(out, nullptr);
  PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(out);
  ASSERT_NE(m, nullptr);
  const cv::Point2d px = *road.groundToImage({1.0, 15.0});
  double gx = 0, gz = 0;
  ASSERT_TRUE(ppd_ego_motion_meta_image_to_ground(m, px.x / 2, px.y / 2, 640, 360, &gx, &gz));
  EXPECT_NEAR(gx, 1.0, 1e-6);
  EXPECT_NEAR(gz, 15.0, 1e-6);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  std::remove(file.c_str());
}

TEST(PpdOdometry, UnreadableGroundCalibrationIsAnElementError) {
  expectPipelineError("videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=320,height=240 "
                      "! ppdodometry ground-calibration=/no/such/ground.yaml ! fakesink",
                      "ground calibration");
}
