// ppdbin: the analysis chain as one element. Its properties are the
// children's (same ranges and defaults, set through), overlay on and off
// puts ppdoverlay in and out, any raw format goes in, and as playbin's
// video filter on a rendered drive it runs to EOS with event metas on the
// buffers the sink gets.
#include "meta_samples.hpp"
#include "pipeline.hpp"
#include "test_encoding.hpp"

#include <ppd/ppdmeta.h>

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <mutex>
#include <set>
#include <string>

using namespace ppd::test;
namespace fs = std::filesystem;

namespace {

GParamSpec* find(GstElement* e, const char* name) {
  return g_object_class_find_property(G_OBJECT_GET_CLASS(e), name);
}

// The range and default of two properties are the same.
void expectSameSpec(GParamSpec* a, GParamSpec* b, const std::string& what) {
  ASSERT_NE(a, nullptr) << what;
  ASSERT_NE(b, nullptr) << what;
  ASSERT_EQ(G_PARAM_SPEC_TYPE(a), G_PARAM_SPEC_TYPE(b)) << what;
  EXPECT_EQ(a->value_type, b->value_type) << what;
  GValue da = G_VALUE_INIT, db = G_VALUE_INIT;
  g_value_init(&da, a->value_type);
  g_value_init(&db, b->value_type);
  g_param_value_set_default(a, &da);
  g_param_value_set_default(b, &db);
  EXPECT_EQ(g_param_values_cmp(a, &da, &db), 0) << what << ": default";
  g_value_unset(&da);
  g_value_unset(&db);
  if (G_IS_PARAM_SPEC_DOUBLE(a)) {
    EXPECT_EQ(G_PARAM_SPEC_DOUBLE(a)->minimum, G_PARAM_SPEC_DOUBLE(b)->minimum) << what;
    EXPECT_EQ(G_PARAM_SPEC_DOUBLE(a)->maximum, G_PARAM_SPEC_DOUBLE(b)->maximum) << what;
  } else if (G_IS_PARAM_SPEC_UINT(a)) {
    EXPECT_EQ(G_PARAM_SPEC_UINT(a)->minimum, G_PARAM_SPEC_UINT(b)->minimum) << what;
    EXPECT_EQ(G_PARAM_SPEC_UINT(a)->maximum, G_PARAM_SPEC_UINT(b)->maximum) << what;
  }
}

// Counts what reaches `sink` into `seen`.
void probeSink(GstElement* sink, AnalysedFrames& seen) {
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad*, GstPadProbeInfo* info, gpointer data) {
        static_cast<AnalysedFrames*>(data)->count(GST_PAD_PROBE_INFO_BUFFER(info));
        return GST_PAD_PROBE_OK;
      },
      &seen, nullptr);
  gst_object_unref(pad);
}

}  // namespace

TEST(PpdBin, ProxiedPropertiesAreTheChildrensUnderTheirNames) {
  GstElement* bin = gst_element_factory_make("ppdbin", nullptr);
  ASSERT_NE(bin, nullptr);
  const struct {
    const char* name;
    const char* child;
    const char* child_property;
  } proxies[] = {
      {"calibration", "odometry", "calibration"}, {"fx", "odometry", "fx"}, {"fy", "odometry", "fy"},
      {"cx", "odometry", "cx"}, {"cy", "odometry", "cy"}, {"hfov", "odometry", "hfov"},
      {"camera-height", "odometry", "camera-height"}, {"camera-pitch", "odometry", "camera-pitch"},
      {"ground-calibration", "odometry", "ground-calibration"}, {"detector", "detect", "detector"},
      {"detector-model", "detect", "model"}, {"detector-config", "detect", "config"},
      {"vehicle-model", "detect", "vehicle-model"}, {"detect-interval", "detect", "interval"},
      {"detect-max-interval", "detect", "max-interval"}, {"detector-input-size", "detect", "model-input-size"},
      {"detect-threads", "detect", "threads"},
      {"track-birth-score", "track", "birth-score"}, {"events-model", "events", "model"}, {"events-threshold", "events", "threshold"},
  };
  for (const auto& p : proxies) {
    GstElement* child = gst_bin_get_by_name(GST_BIN(bin), p.child);
    ASSERT_NE(child, nullptr) << p.child;
    expectSameSpec(find(bin, p.name), find(child, p.child_property), p.name);
    gst_object_unref(child);
  }

  g_object_set(bin, "fx", 554.25, "camera-height", 1.65, "detect-interval", 3u, "events-model", "/x/model.json",
               nullptr);
  gst_util_set_object_arg(G_OBJECT(bin), "detector", "dnn");
  GstElement* odo = gst_bin_get_by_name(GST_BIN(bin), "odometry");
  GstElement* det = gst_bin_get_by_name(GST_BIN(bin), "detect");
  GstElement* ev = gst_bin_get_by_name(GST_BIN(bin), "events");
  double fx = 0, height = 0;
  guint interval = 0;
  gchar* model = nullptr;
  gint backend = -1, bin_backend = -2;
  g_object_get(odo, "fx", &fx, "camera-height", &height, nullptr);
  g_object_get(det, "interval", &interval, "detector", &backend, nullptr);
  g_object_get(ev, "model", &model, nullptr);
  g_object_get(bin, "detector", &bin_backend, nullptr);
  EXPECT_EQ(fx, 554.25);
  EXPECT_EQ(height, 1.65);
  EXPECT_EQ(interval, 3u);
  EXPECT_STREQ(model, "/x/model.json");
  EXPECT_EQ(backend, bin_backend);
  GEnumValue* dnn = g_enum_get_value_by_nick(G_ENUM_CLASS(g_type_class_peek(find(det, "detector")->value_type)), "dnn");
  ASSERT_NE(dnn, nullptr);
  EXPECT_EQ(backend, dnn->value);
  g_free(model);
  gst_object_unref(odo);
  gst_object_unref(det);
  gst_object_unref(ev);
  gst_object_unref(bin);
}

TEST(PpdBin, OverlayOnAndOff) {
  GstElement* bin = gst_element_factory_make("ppdbin", nullptr);
  GParamSpec* p = find(bin, "overlay");
  ASSERT_NE(p, nullptr);
  EXPECT_FALSE(G_PARAM_SPEC_BOOLEAN(p)->default_value);
  GstElement* o = gst_bin_get_by_name(GST_BIN(bin), "overlay");
  EXPECT_EQ(o, nullptr) << "no overlay by default";
  g_object_set(bin, "overlay", TRUE, nullptr);
  o = gst_bin_get_by_name(GST_BIN(bin), "overlay");
  ASSERT_NE(o, nullptr);
  gst_object_unref(o);
  g_object_set(bin, "overlay", FALSE, nullptr);
  EXPECT_EQ(gst_bin_get_by_name(GST_BIN(bin), "overlay"), nullptr);
  g_object_set(bin, "overlay", TRUE, nullptr);
  gboolean on = FALSE;
  g_object_get(bin, "overlay", &on, nullptr);
  EXPECT_TRUE(on);
  gst_object_unref(bin);
}

// A format the analysis does not read (RGB) is converted inside; the
// buffers leave with the ego motion and the tracks.
TEST(PpdBin, AnyRawFormatGoesInAndMetasComeOut) {
  for (const char* overlay : {"false", "true"}) {
    GstElement* p = parseLaunch(
        std::string("videotestsrc num-buffers=6 pattern=smpte ! video/x-raw,format=RGB,width=320,height=240,"
                    "framerate=10/1 ! ppdbin overlay=") +
        overlay + " fx=277.1 fy=277.1 ! fakesink name=sink");
    ASSERT_NE(p, nullptr);
    AnalysedFrames seen;
    forEachBufferInto(p, "sink", [&seen](GstBuffer* b) { seen.count(b); });
    const PipelineResult r = runToEos(p, 60);
    gst_object_unref(p);
    EXPECT_TRUE(r.eos) << r.error;
    expectAllAnalysed(seen, 6);
  }
}

// playbin feeds its video filter what the decoder gives: a simulated
// sudden acceleration, VP8 in WebM, through playbin video-filter=ppdbin.
TEST(PpdBin, AsPlaybinsVideoFilterEventsReachTheSink) {
  const std::string video = tempPath("drive.webm");
  GstElement* enc = parseLaunch(
      "ppdsimsrc scenario=sudden-acceleration seed=2 ! video/x-raw,width=640,height=360,framerate=30/1 "
      "! videoconvert ! " + std::string(kVp8Encoder) + " ! webmmux ! filesink location=" +
      video);
  ASSERT_NE(enc, nullptr);
  const PipelineResult made = runToEos(enc, 120);
  gst_object_unref(enc);
  ASSERT_TRUE(made.eos) << "could not render the drive: " << made.error;

  GstElement* play = gst_element_factory_make("playbin", nullptr);
  ASSERT_NE(play, nullptr);
  GstElement* filter = gst_element_factory_make("ppdbin", nullptr);
  g_object_set(filter, "fx", 554.256, "fy", 554.256, "camera-height", 1.4, "overlay", TRUE, nullptr);
  GstElement* sink = gst_element_factory_make("fakesink", nullptr);
  g_object_set(sink, "sync", FALSE, nullptr);
  AnalysedFrames seen;
  probeSink(sink, seen);
  gchar* uri = gst_filename_to_uri(video.c_str(), nullptr);
  g_object_set(play, "uri", uri, "video-filter", filter, "video-sink", sink, "audio-sink",
               gst_element_factory_make("fakesink", nullptr), nullptr);
  g_free(uri);
  const PipelineResult r = runToEos(play, 120);
  gst_object_unref(play);
  std::error_code ec;
  fs::remove_all(fs::path(video).parent_path(), ec);

  ASSERT_TRUE(r.eos) << r.error;
  EXPECT_GE(seen.buffers, 400);  // 14 s at 30 fps
  EXPECT_EQ(seen.with_ego, seen.buffers);
  EXPECT_EQ(seen.with_tracks, seen.buffers);
  std::string types;
  for (const std::string& t : seen.events) types += " " + t;
  EXPECT_EQ(seen.events.count("sudden-acceleration"), 1u) << "events seen:" << types << "; buffers " << seen.buffers;
}
