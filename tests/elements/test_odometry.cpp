// ppdodometry: a valid ego-motion meta on every buffer of a drive, right
// speeds on a rendered drive, and blank or frozen video handled calmly.
#include "bus_harness.hpp"
#include "pipeline.hpp"
#include "test_paths.hpp"

#include "ppd/camera.hpp"
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"

#include <ppd/ppdmeta.h>

#include <gst/check/gstharness.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

// One black 640x360 GRAY8 frame through the harness's element, and what came out.
GstBuffer* pushBlackFrame(GstHarness* h) {
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=640,height=360,framerate=30/1");
  return gst_harness_push_and_pull(h, gst_buffer_new_wrapped(g_new0(guint8, 640 * 360), 640 * 360));
}

struct Ego {
  bool valid;
  double speed, z;
  bool homography;
};

// A buffer probe on the sink pad of the element named `name` in `p`.
void probeSinkOf(GstElement* p, const char* name, GstPadProbeCallback callback, gpointer data) {
  GstElement* e = gst_bin_get_by_name(GST_BIN(p), name);
  GstPad* pad = gst_element_get_static_pad(e, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, callback, data, nullptr);
  gst_object_unref(pad);
  gst_object_unref(e);
}

GstPadProbeReturn collect(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* out = static_cast<std::vector<Ego>*>(data);
  PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(GST_PAD_PROBE_INFO_BUFFER(info));
  out->push_back(m ? Ego{bool(m->valid), m->speed, m->z, ppd_ego_motion_meta_get_homography(m) != nullptr}
                   : Ego{false, -1, 0, false});
  return GST_PAD_PROBE_OK;
}

// Frames of a rendered drive that reach ppdodometry, by frame number.
using Keep = std::function<bool(long frame)>;

struct Measured {
  long frame;
  double speed;
  bool valid;
};

GstPadProbeReturn dropFrames(GstPad*, GstPadProbeInfo* info, gpointer data) {
  const Keep& keep = *static_cast<Keep*>(data);
  const GstClockTime pts = GST_BUFFER_PTS(GST_PAD_PROBE_INFO_BUFFER(info));
  return keep(long(std::llround(double(pts) * 30 / GST_SECOND))) ? GST_PAD_PROBE_OK : GST_PAD_PROBE_DROP;
}

GstPadProbeReturn collectTimed(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* out = static_cast<std::vector<Measured>*>(data);
  GstBuffer* buf = GST_PAD_PROBE_INFO_BUFFER(info);
  PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(buf);
  out->push_back({long(std::llround(double(GST_BUFFER_PTS(buf)) * 30 / GST_SECOND)), m ? m->speed : -1,
                  m && m->valid});
  return GST_PAD_PROBE_OK;
}

// The sudden-acceleration drive (standing, then 0 to 13-16 m/s at about
// 4 m/s², 14 s at 30 fps, 640x360) through ppdodometry with only the frames
// `keep` lets through: what it measured, and the truth of every frame.
std::vector<Measured> measureDrive(Keep keep, std::vector<ppd::odo::EgoSample>& truth) {
  const std::string gt = tempPath("drive.json");
  GstElement* p = parseLaunch("ppdsimsrc scenario=sudden-acceleration seed=1 ground-truth=" + gt +
                              " ! video/x-raw,format=I420,width=640,height=360,framerate=30/1 "
                              "! ppdodometry name=odo fx=554.256 fy=554.256 camera-height=1.4 ! fakesink name=sink");
  std::vector<Measured> seen;
  if (!p) return seen;
  probeSinkOf(p, "odo", dropFrames, &keep);
  probeSinkOf(p, "sink", collectTimed, &seen);
  PipelineResult r = runToEos(p, 240);
  gst_object_unref(p);
  EXPECT_TRUE(r.eos) << r.error;
  truth = ppd::odo::readSimulatorTruth(gt);
  return seen;
}

// Relative speed error over the frames measured while the truth moves
// faster than 2 m/s, from the second measured frame after `from` on (the
// filter's start): RMS, and the largest.
struct SpeedError {
  int frames = 0;
  double rms = 0, max = 0;
};

SpeedError speedError(const std::vector<Measured>& seen, const std::vector<ppd::odo::EgoSample>& truth,
                      long from = 0) {
  SpeedError e;
  int after = 0;
  for (const Measured& m : seen) {
    if (m.frame < from || m.frame >= long(truth.size())) continue;
    if (++after <= 2) continue;
    const double v = truth[std::size_t(m.frame)].speed;
    if (v < 2.0) continue;
    const double rel = (m.speed - v) / v;
    e.frames++;
    e.rms += rel * rel;
    e.max = std::max(e.max, std::abs(rel));
  }
  if (e.frames) e.rms = std::sqrt(e.rms / e.frames);
  return e;
}

}  // namespace

TEST(PpdOdometry, SpeedsStayRightWhenFramesAreDropped) {
  // The element divides each step by the time between the frames it was
  // given (their timestamps), not by the frame rate: with half, a third or a
  // random 60 % of the frames the speeds stay within 5 % of the truth.
  std::mt19937 random(7);
  std::vector<bool> random_keep(600);
  for (std::size_t i = 0; i < random_keep.size(); i++) random_keep[i] = random() % 10 < 6 || i == 0;
  const std::vector<std::pair<const char*, Keep>> cases = {
      {"every frame", [](long) { return true; }},
      {"every 2nd", [](long f) { return f % 2 == 0; }},
      {"every 3rd", [](long f) { return f % 3 == 0; }},
      {"random 60 %", [&](long f) { return f < 0 || f >= long(random_keep.size()) || random_keep[std::size_t(f)]; }},
  };
  for (const auto& [name, keep] : cases) {
    std::vector<ppd::odo::EgoSample> truth;
    const std::vector<Measured> seen = measureDrive(keep, truth);
    ASSERT_GT(truth.size(), 400u) << name;
    const SpeedError e = speedError(seen, truth);
    std::printf("%-12s %4zu of %zu frames, moving %d: speed error RMS %.2f %%, max %.2f %%\n", name, seen.size(),
                truth.size(), e.frames, 100 * e.rms, 100 * e.max);
    EXPECT_GT(e.frames, int(seen.size()) / 3) << name;
    EXPECT_LT(e.rms, 0.05) << name;
  }
}

TEST(PpdOdometry, AGapInTheVideoIsNotMeasuredAcross) {
  // Five seconds missing mid-acceleration (frames 180 to 329): beyond
  // max-gap, the step over the gap is not taken for motion; speeds after it
  // are measured afresh, within 5 % once the filter has two frames.
  std::vector<ppd::odo::EgoSample> truth;
  const std::vector<Measured> seen = measureDrive([](long f) { return f < 180 || f >= 330; }, truth);
  ASSERT_GT(truth.size(), 400u);
  std::size_t first_after = 0;
  while (first_after < seen.size() && seen[first_after].frame < 330) first_after++;
  ASSERT_LT(first_after + 10, seen.size());
  // The first frame after the gap has nothing to compare with: no speed of
  // 150 frames' motion over one frame's time, nor over the gap's 5 s.
  EXPECT_FALSE(seen[first_after].valid);
  for (std::size_t i = first_after; i < seen.size(); i++)
    EXPECT_LT(seen[i].speed, 1.3 * truth[std::size_t(seen[i].frame)].speed + 0.5) << "frame " << seen[i].frame;
  const SpeedError e = speedError(seen, truth, 330);
  std::printf("after the gap: %d frames, speed error RMS %.2f %%, max %.2f %%\n", e.frames, 100 * e.rms, 100 * e.max);
  EXPECT_LT(e.rms, 0.05);
}

TEST(PpdOdometry, EveryBufferOfARenderedDriveGetsAValidMeta) {
  // The cruise scenario at 12.5 m/s or less, 640x360 (fx from the 60 degree camera).
  GstElement* p = parseLaunch(
      "ppdsimsrc scenario=cruise seed=1 num-buffers=90 ! video/x-raw,format=I420,width=640,height=360 "
      "! ppdodometry name=odo fx=554.256 fy=554.256 camera-height=1.4 ! fakesink name=sink");
  ASSERT_NE(p, nullptr);
  std::vector<Ego> seen;
  probeSinkOf(p, "sink", collect, &seen);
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
  BusHarness harness(gst_harness_new("ppdodometry"), "video/x-raw,format=GRAY8,width=320,height=240,framerate=10/1");
  GstHarness* h = harness.h;
  GstBus* bus = harness.bus;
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
  GstBuffer* out = pushBlackFrame(h);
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

namespace {

struct StructureFree {
  void operator()(GstStructure* s) const { gst_structure_free(s); }
};
using Structure = std::unique_ptr<GstStructure, StructureFree>;

// A rendered drive of tests/data (`scenario`, a file name there) through
// `chain`, and the ppd-camera messages it posted, parsed, in order.
struct CameraRun {
  PipelineResult result;
  std::vector<Structure> cameras;
};
CameraRun playDrive(const char* scenario, const std::string& chain) {
  CameraRun run;
  GstElement* p =
      parseLaunch("ppdsimsrc scenario=" + sourceRoot() + "/tests/data/" + scenario + ".json " + chain);
  if (!p) return run;
  run.result = runToEos(p, 120);
  gst_object_unref(p);
  for (const std::string& text : run.result.element_messages) {
    Structure s(gst_structure_from_string(text.c_str(), nullptr));
    if (s && gst_structure_has_name(s.get(), "ppd-camera")) run.cameras.push_back(std::move(s));
  }
  return run;
}

double field(const GstStructure* s, const char* name) {
  double v = NAN;
  gst_structure_get_double(s, name, &v);
  return v;
}

}  // namespace

TEST(PpdOdometry, WithoutACalibrationItLearnsTheCameraAndSaysSo) {
  // The rendered drive's camera: 72 degrees, 1.25 m, 3 degrees down, at
  // 640x360 (fx 440.4); the element starts from 60 degrees and 1.4 m.
  const CameraRun run = playDrive("self-calibration-drive", "seed=11 ! video/x-raw,format=I420,width=640,height=360,"
                                                              "framerate=15/1 ! ppdodometry ! fakesink");
  ASSERT_TRUE(run.result.eos) << run.result.error;
  EXPECT_NE(run.result.warning.find("learning the camera"), std::string::npos) << run.result.warning;
  ASSERT_GE(run.cameras.size(), 2u);
  const GstStructure* last = run.cameras.back().get();
  gboolean final = FALSE;
  EXPECT_TRUE(gst_structure_get_boolean(last, "final", &final) && final);
  const double fx_true = 320 / std::tan(36 * M_PI / 180);
  std::printf("final camera: %s\n", run.result.element_messages.back().c_str());
  EXPECT_STREQ(gst_structure_get_string(last, "focal-from"), "turns");
  EXPECT_NEAR(field(last, "fx") / fx_true, 1.0, 0.08);
  EXPECT_STREQ(gst_structure_get_string(last, "camera-height-from"), "lane-width");
  EXPECT_NEAR(field(last, "camera-height"), 1.25, 0.08);
  EXPECT_NEAR(field(last, "camera-pitch"), 3.0, 0.5);
  // The odometry works with what it learnt, moving towards it.
  EXPECT_LT(std::abs(field(last, "working-fx") / field(last, "fx") - 1),
            std::abs(field(run.cameras.front().get(), "working-fx") / field(last, "fx") - 1));
}

TEST(PpdOdometry, AGivenFocalLengthAndHeightAreKeptAndReportedAsGiven) {
  const CameraRun run = playDrive("self-calibration-straight", "seed=5 num-buffers=60 ! video/x-raw,format=I420,"
                                                                 "width=640,height=360 ! ppdodometry fx=443.2 "
                                                                 "fy=443.2 ! fakesink");
  ASSERT_TRUE(run.result.eos) << run.result.error;
  ASSERT_FALSE(run.cameras.empty()) << "the height is still learnt, and said";
  const GstStructure* last = run.cameras.back().get();
  EXPECT_STREQ(gst_structure_get_string(last, "focal-from"), "given");
  EXPECT_DOUBLE_EQ(field(last, "fx"), 443.2);
  EXPECT_DOUBLE_EQ(field(last, "working-fx"), 443.2);
  EXPECT_DOUBLE_EQ(field(last, "focal-sigma"), 0.0);

  // Both given: nothing to learn, nothing posted.
  const CameraRun given = playDrive("self-calibration-straight", "seed=5 num-buffers=30 ! video/x-raw,format=I420,"
                                                                   "width=640,height=360 ! ppdodometry fx=443.2 "
                                                                   "fy=443.2 camera-height=1.25 ! fakesink");
  ASSERT_TRUE(given.result.eos) << given.result.error;
  EXPECT_TRUE(given.cameras.empty());
}

TEST(PpdOdometry, ASavedCameraIsReadBackWithItsHeight) {
  // A calibration file with the mount (as ppd-record --save-calibration
  // writes it) sets the road's homography: a point 15 m ahead on a 1.2 m
  // high camera's road maps back to 15 m.
  ppd::odo::CameraEstimate e;
  e.intrinsics = ppd::Intrinsics::fromHorizontalFov(640, 360, 70.0);
  e.mount = ppd::CameraMount{1.2, 0.0};
  const std::string file = tempPath("camera.yaml");
  ppd::odo::writeCameraCalibration(file, e);
  GstHarness* h = gst_harness_new_parse(("ppdodometry calibration=" + file).c_str());
  GstBuffer* out = pushBlackFrame(h);
  ASSERT_NE(out, nullptr);
  PpdEgoMotionMeta* m = ppd_buffer_get_ego_motion_meta(out);
  ASSERT_NE(m, nullptr);
  const ppd::GroundPlane road(e.intrinsics, e.mount);
  const cv::Point2d px = *road.groundToImage({0.5, 15.0});
  double gx = 0, gz = 0;
  ASSERT_TRUE(ppd_ego_motion_meta_image_to_ground(m, px.x, px.y, 640, 360, &gx, &gz));
  EXPECT_NEAR(gz, 15.0, 1e-6);
  EXPECT_NEAR(gx, 0.5, 1e-6);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  std::remove(file.c_str());
}
