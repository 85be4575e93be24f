// ppddetect: road users found with the right road positions, every searched
// frame metered, bad models refused at start, blank frames handled calmly.
#include "bus_harness.hpp"
#include "pipeline.hpp"
#include "test_paths.hpp"
#include "video_buffers.hpp"

#include "ppd/camera.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>
#include <gst/video/gstvideometa.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

// The harness's input: BGR frames of `bgr`'s size at 10 fps.
void setBgrCaps(GstHarness* h, const cv::Mat& bgr) {
  gst_harness_set_src_caps_str(
      h, ("video/x-raw,format=BGR,width=" + std::to_string(bgr.cols) + ",height=" + std::to_string(bgr.rows) +
          ",framerate=10/1").c_str());
}

// KITTI's colour camera (P2) for a frame of its size.
ppd::Intrinsics kittiColourCamera(const cv::Mat& bgr) {
  ppd::Intrinsics k;
  k.fx = k.fy = 707.0493;
  k.cx = 604.0814;
  k.cy = 180.5066;
  k.width = bgr.cols;
  k.height = bgr.rows;
  return k;
}

// A KITTI frame as a BGR buffer (`index` times 100 ms), with the road as
// ppdodometry would give it for that camera 1.65 m up.
GstBuffer* kittiFrame(const cv::Mat& bgr, int index) {
  const cv::Matx33d H = ppd::GroundPlane(kittiColourCamera(bgr), {1.65, 0.0}).imageToGroundMatrix();
  GstBuffer* in = bgrBuffer(bgr);
  GST_BUFFER_PTS(in) = GstClockTime(index) * 100 * GST_MSECOND;
  GST_BUFFER_DURATION(in) = 100 * GST_MSECOND;
  ppd_ego_motion_meta_set_homography(ppd_buffer_add_ego_motion_meta(in), H.val, guint(bgr.cols), guint(bgr.rows));
  return in;
}

bool hasTheKittiCar(GstBuffer* out) {
  const PpdObjectsMeta* m = ppd_buffer_get_objects_meta(out);
  for (guint i = 0; m && i < m->n_objects; i++)
    if (m->objects[i].object_class == PPD_OBJECT_CLASS_VEHICLE && std::abs(m->objects[i].x + m->objects[i].w / 2 - 678) < 15)
      return true;
  return false;
}

}  // namespace

TEST(PpdDetect, FindsTheKittiCarAtItsPlaceOnTheRoad) {
  const std::string model = sharedData() + "/models/yolox-nano/yolox_nano.onnx";
  const std::string image = sharedData() + "/detection/kitti-object/image_2/000002.png";
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "no models under PPD_SHARED_DATA=" << sharedData();
  const cv::Mat bgr = cv::imread(image);
  ASSERT_FALSE(bgr.empty());
  GstHarness* h = gst_harness_new_parse(("ppddetect detector=dnn model=" + model).c_str());
  setBgrCaps(h, bgr);
  const ppd::Intrinsics k = kittiColourCamera(bgr);
  GstBuffer* out = gst_harness_push_and_pull(h, kittiFrame(bgr, 0));
  ASSERT_NE(out, nullptr);
  PpdObjectsMeta* m = ppd_buffer_get_objects_meta(out);
  ASSERT_NE(m, nullptr);
  // label_2/000002.txt: a car 657-700 x 190-223 px. The road there lies
  // 2.27 m below the camera, not 1.65 (it runs downhill), so a flat road puts
  // the car nearer than its label's 32 m: the element must give where the
  // labelled box's bottom centre falls on that flat road, within 10 %.
  const auto expected = ppd::GroundPlane(k, {1.65, 0.0}).imageToGround({678.7, 223.4});
  ASSERT_TRUE(expected.has_value());
  bool found = false;
  for (guint i = 0; i < m->n_objects; i++) {
    const PpdObject& o = m->objects[i];
    if (o.object_class != PPD_OBJECT_CLASS_VEHICLE || std::abs(o.x + o.w / 2 - 678) > 15) continue;
    found = true;
    EXPECT_EQ(o.vehicle_type, PPD_VEHICLE_TYPE_CAR);
    EXPECT_STREQ(ppd_object_get_detector_name(&o), "yolox");
    ASSERT_TRUE(o.has_ground);
    EXPECT_NEAR(o.ground_z, expected->y, 0.1 * expected->y);
    EXPECT_NEAR(o.ground_x, expected->x, 0.1 * expected->y);
  }
  EXPECT_TRUE(found);
  // One region-of-interest meta per object, for elements that know only those.
  guint rois = 0;
  gpointer state = nullptr;
  while (gst_buffer_iterate_meta_filtered(out, &state, GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE)) rois++;
  EXPECT_EQ(rois, m->n_objects);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
}

TEST(PpdDetect, BlankFramesGiveEmptyMetasOnEveryIntervalAndOneWarningWithoutARoad) {
  BusHarness harness(gst_harness_new_parse("ppddetect interval=3"),
                     "video/x-raw,format=I420,width=320,height=240,framerate=30/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  int searched = 0;
  for (int i = 0; i < 9; i++) {
    GstBuffer* in = gst_harness_create_buffer(h, 320 * 240 * 3 / 2);
    gst_buffer_memset(in, 0, 16, 320 * 240 * 3 / 2);
    GstBuffer* out = gst_harness_push_and_pull(h, in);
    ASSERT_NE(out, nullptr);
    if (PpdObjectsMeta* m = ppd_buffer_get_objects_meta(out)) {
      searched++;
      EXPECT_EQ(m->n_objects, 0u);
      EXPECT_EQ(i % 3, 0) << "frame " << i;
    }
    gst_buffer_unref(out);
  }
  EXPECT_EQ(searched, 3);
  int warnings, errors;
  countMessages(bus, warnings, errors);
  EXPECT_EQ(warnings, 1);  // no ego-motion meta: said once, not per frame
  EXPECT_EQ(errors, 0);
}

TEST(PpdDetect, MissingOrCorruptModelIsAnErrorAtStart) {
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect detector=dnn model=/no/such/model.onnx ! fakesink",
                      "cannot read model");
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect detector=dnn ! fakesink", "needs a model");
  // The size is checked before the file: no network has cells of 100 px.
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect detector=dnn model-input-size=100 "
                      "model=/no/such/model.onnx ! fakesink",
                      "not a multiple of 32");
  const std::string bad = tempPath("corrupt.onnx");
  FILE* f = std::fopen(bad.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a network at all", f);
  std::fclose(f);
  expectPipelineError("videotestsrc num-buffers=3 ! ppddetect detector=dnn model=" + bad + " ! fakesink",
                      "not a model OpenCV can read");
  std::remove(bad.c_str());
}

namespace {

// Pedestrians ppddetect finds in `frames` (BGR, one size) with these extra properties.
int pedestrians(const std::vector<cv::Mat>& frames, const std::string& properties) {
  GstHarness* h = gst_harness_new_parse(("ppddetect vehicle-model=\"\" " + properties).c_str());
  setBgrCaps(h, frames[0]);
  int n = 0;
  for (const cv::Mat& bgr : frames) {
    GstBuffer* out = gst_harness_push_and_pull(h, bgrBuffer(bgr));
    if (!out) break;
    if (PpdObjectsMeta* m = ppd_buffer_get_objects_meta(out))
      for (guint i = 0; i < m->n_objects; i++) n += m->objects[i].object_class == PPD_OBJECT_CLASS_PEDESTRIAN;
    gst_buffer_unref(out);
  }
  gst_harness_teardown(h);
  return n;
}

}  // namespace

TEST(PpdDetect, InpaintingVerificationIsAPropertyAndDropsWhatItJudgesBackground) {
  GstElement* e = gst_element_factory_make("ppddetect", nullptr);
  ASSERT_NE(e, nullptr);
  gboolean on = FALSE;
  gdouble threshold = -1;
  g_object_get(e, "inpainting-verification", &on, "inpainting-threshold", &threshold, nullptr);
  EXPECT_TRUE(on);  // HOG: it removes many more false pedestrians than true ones
  EXPECT_GT(threshold, 0.0);
  EXPECT_LT(threshold, 1.0);
  gst_util_set_object_arg(G_OBJECT(e), "detector", "dnn");
  g_object_get(e, "inpainting-verification", &on, nullptr);
  EXPECT_FALSE(on);  // the DNN: it would lose more true pedestrians than it removes false ones
  g_object_set(e, "inpainting-verification", TRUE, "inpainting-threshold", 0.5, nullptr);
  g_object_get(e, "inpainting-verification", &on, "inpainting-threshold", &threshold, nullptr);
  EXPECT_TRUE(on);  // once set, whatever the backend
  EXPECT_DOUBLE_EQ(threshold, 0.5);
  gst_util_set_object_arg(G_OBJECT(e), "detector", "hog-daimler");
  g_object_set(e, "inpainting-verification", FALSE, nullptr);
  g_object_get(e, "inpainting-verification", &on, nullptr);
  EXPECT_FALSE(on);
  gst_object_unref(e);

  // Dashcam frames without a pedestrian, searched without a road: the HOG
  // people detector finds some anyway. Threshold 0 keeps every one, 1 none
  // (nothing is more unlike its inpainting than 1).
  const std::string clip = sharedData() + "/dashcam/test_video.mp4";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << "no dashcam clips under PPD_SHARED_DATA=" << sharedData();
  cv::VideoCapture cap(clip);
  std::vector<cv::Mat> frames;
  cv::Mat f;
  for (int i = 0; i < 40 && cap.read(f); i++)
    if (i % 20 == 0) frames.push_back(f.clone());  // 1280x720: at half size HOG finds nothing there
  ASSERT_FALSE(frames.empty());
  const int plain = pedestrians(frames, "inpainting-verification=false");
  ASSERT_GT(plain, 0);
  EXPECT_EQ(pedestrians(frames, "inpainting-threshold=0"), plain);
  EXPECT_EQ(pedestrians(frames, "inpainting-threshold=1"), 0);
}


// interval=0: the detector on its own thread. Frames pushed faster than it
// detects all come out, in order, each detected one with its own car, one
// at least every max-interval frames; the others pass without objects.
TEST(PpdDetect, AutoIntervalLetsFramesPassWhileItDetectsAndKeepsTheirOrder) {
  const std::string model = sharedData() + "/models/yolox-nano/yolox_nano.onnx";
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "no models under PPD_SHARED_DATA=" << sharedData();
  const cv::Mat bgr = cv::imread(sharedData() + "/detection/kitti-object/image_2/000002.png");
  ASSERT_FALSE(bgr.empty());
  const std::string launch = "ppddetect interval=0 max-interval=3 detector=dnn model=" + model;
  BusHarness harness(gst_harness_new_parse(launch.c_str()), nullptr);
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
  setBgrCaps(h, bgr);
  const int n = 12;
  for (int i = 0; i < n; i++) ASSERT_EQ(gst_harness_push(h, kittiFrame(bgr, i)), GST_FLOW_OK);
  // A serialized event lets every frame before it out first.
  const guint before = gst_harness_buffers_received(h);
  EXPECT_LT(before, guint(n));  // frames were waiting for a detection
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  ASSERT_EQ(gst_harness_buffers_in_queue(h), guint(n));
  int detected = 0, since = 0;
  for (int i = 0; i < n; i++) {
    GstBuffer* out = gst_harness_pull(h);
    ASSERT_NE(out, nullptr);
    EXPECT_EQ(GST_BUFFER_PTS(out), GstClockTime(i) * 100 * GST_MSECOND);
    if (ppd_buffer_get_objects_meta(out)) {
      EXPECT_TRUE(hasTheKittiCar(out)) << "frame " << i;
      detected++;
      since = 0;
    } else {
      EXPECT_GT(i, 0) << "the first frame is detected";
      EXPECT_LT(++since, 3) << "frame " << i << ": max-interval 3 passed";
    }
    gst_buffer_unref(out);
  }
  // One detection takes far longer than pushing a frame: some frames passed
  // undetected, and at least every third was detected.
  EXPECT_LT(detected, n);
  EXPECT_GE(detected, n / 3);
  // The rate it reached, said at the end.
  guint frames = 0, detections = 0;
  while (GstMessage* msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ELEMENT)) {
    const GstStructure* s = gst_message_get_structure(msg);
    if (gst_structure_has_name(s, "ppd-detect-rate")) {
      guint f = 0, d = 0;
      gst_structure_get_uint(s, "frames", &f);
      gst_structure_get_uint(s, "detections", &d);
      frames += f;
      detections += d;
    }
    gst_message_unref(msg);
  }
  EXPECT_EQ(frames, guint(n));
  EXPECT_EQ(detections, guint(detected));
}

// A flush (a seek) drops the frames waiting for the detector, and the
// stream goes on; stopping with frames held leaks nothing (ASan) and does
// not hang.
TEST(PpdDetect, AutoIntervalDropsHeldFramesOnAFlushAndStopsWithFramesHeld) {
  const std::string model = sharedData() + "/models/yolox-nano/yolox_nano.onnx";
  if (!std::filesystem::exists(model)) GTEST_SKIP() << "no models under PPD_SHARED_DATA=" << sharedData();
  const cv::Mat bgr = cv::imread(sharedData() + "/detection/kitti-object/image_2/000002.png");
  ASSERT_FALSE(bgr.empty());
  GstHarness* h = gst_harness_new_parse(("ppddetect interval=0 detector=dnn model=" + model).c_str());
  setBgrCaps(h, bgr);
  for (int i = 0; i < 4; i++) ASSERT_EQ(gst_harness_push(h, kittiFrame(bgr, i)), GST_FLOW_OK);
  const guint out_before_flush = gst_harness_buffers_received(h);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_flush_start()));
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_flush_stop(TRUE)));
  EXPECT_EQ(gst_harness_buffers_received(h), out_before_flush);  // the held ones were dropped
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_segment(&segment)));
  for (int i = 0; i < 3; i++) ASSERT_EQ(gst_harness_push(h, kittiFrame(bgr, 10 + i)), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  EXPECT_EQ(gst_harness_buffers_received(h), out_before_flush + 3);
  // The first frame after the flush is detected again.
  GstBuffer* out = nullptr;
  for (guint i = 0; i <= out_before_flush; i++) {
    if (out) gst_buffer_unref(out);
    out = gst_harness_pull(h);
  }
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(GST_BUFFER_PTS(out), 1000 * GST_MSECOND);
  EXPECT_TRUE(hasTheKittiCar(out));
  gst_buffer_unref(out);
  // Frames held at teardown (after a flush, which ends the EOS).
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_flush_start()));
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_flush_stop(TRUE)));
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_segment(&segment)));
  for (int i = 0; i < 3; i++) ASSERT_EQ(gst_harness_push(h, kittiFrame(bgr, 20 + i)), GST_FLOW_OK);
  gst_harness_teardown(h);
}

// OpenCV's thread count is set when the element starts: a count given, or
// (threads=0) with interval=0 one core fewer than the machine has; in the
// stream, and by default, the application's own setting stands.
TEST(PpdDetect, ThreadsSetsOpenCvsThreadCountWhenTheElementStarts) {
  const int cores = cv::getNumberOfCPUs();
  if (cores < 2) GTEST_SKIP() << "one core: every setting is one thread";
  const auto threadsAfterStart = [cores](const std::string& props) {
    cv::setNumThreads(cores);  // the application's (no more than the machine has: TBB warns)
    GstHarness* h = gst_harness_new_parse(("ppddetect vehicle-model=\"\" " + props).c_str());
    gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=160,height=120,framerate=10/1");
    gst_harness_play(h);
    const int n = cv::getNumThreads();
    gst_harness_teardown(h);
    EXPECT_EQ(cv::getNumThreads(), cores) << props << ": the application's again after the stop";
    return n;
  };
  EXPECT_EQ(threadsAfterStart("threads=1"), 1);
  EXPECT_EQ(threadsAfterStart("interval=0 threads=0"), cores - 1);
  EXPECT_EQ(threadsAfterStart("interval=1 threads=0"), cores);
  EXPECT_EQ(threadsAfterStart("interval=0"), cores);
  cv::setNumThreads(-1);
}
