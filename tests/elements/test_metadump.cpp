// ppdmetadump: one valid JSON line per buffer, buffers untouched.
#include "meta_samples.hpp"
#include "pipeline.hpp"

#include <gst/check/gstharness.h>
#include <glib/gstdio.h>

#include <fstream>
#include <string>
#include <vector>

using namespace ppd::test;

namespace {

std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

GstPadProbeReturn addMetasProbe(GstPad*, GstPadProbeInfo* info, gpointer) {
  GstBuffer* buf = gst_buffer_make_writable(GST_PAD_PROBE_INFO_BUFFER(info));
  GST_PAD_PROBE_INFO_DATA(info) = buf;
  addSampleMetas(buf, 2);
  return GST_PAD_PROBE_OK;
}

}  // namespace

TEST(PpdMetaDump, ElementIsRegisteredAndDocumented) {
  GstElementFactory* f = gst_element_factory_find("ppdmetadump");
  ASSERT_NE(f, nullptr) << "is GST_PLUGIN_PATH set to the build's plugins folder?";
  GstElement* e = gst_element_factory_create(f, nullptr);
  GParamSpec* p = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "location");
  ASSERT_NE(p, nullptr);
  EXPECT_GT(std::string(g_param_spec_get_blurb(p)).size(), 10u);
  gst_object_unref(e);
  gst_object_unref(f);
}

TEST(PpdMetaDump, HarnessPassesBuffersThroughAndWritesOneLineEach) {
  const std::string path = tempPath("metas.jsonl");
  GstElement* dump = gst_element_factory_make("ppdmetadump", nullptr);
  ASSERT_NE(dump, nullptr);
  g_object_set(dump, "location", path.c_str(), nullptr);
  GstHarness* h = gst_harness_new_with_element(dump, "sink", "src");
  gst_object_unref(dump);
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=4,height=4,framerate=30/1");

  for (int i = 0; i < 4; i++) {
    GstBuffer* in = gst_harness_create_buffer(h, 16);
    GST_BUFFER_PTS(in) = i * GST_SECOND / 30;
    if (i % 2) addSampleMetas(in, guint(i));
    GstBuffer* out = gst_harness_push_and_pull(h, in);
    ASSERT_NE(out, nullptr);
    EXPECT_EQ(GST_BUFFER_PTS(out), GstClockTime(i * GST_SECOND / 30));
    EXPECT_EQ(ppd_buffer_get_tracks_meta(out) != nullptr, i % 2 == 1);
    gst_buffer_unref(out);
  }
  gst_harness_teardown(h);

  auto lines = readLines(path);
  ASSERT_EQ(lines.size(), 4u);
  for (size_t i = 0; i < lines.size(); i++) {
    GstBuffer* parsed = gst_buffer_new();
    GError* err = nullptr;
    ASSERT_TRUE(ppd_buffer_add_metas_from_json(parsed, lines[i].c_str(), &err)) << lines[i];
    GstBuffer* ref = gst_buffer_new();
    if (i % 2) addSampleMetas(ref, guint(i));
    expectSameMetas(ref, parsed);
    EXPECT_NE(lines[i].find("\"pts\":" + std::to_string(i * GST_SECOND / 30)), std::string::npos);
    gst_buffer_unref(ref);
    gst_buffer_unref(parsed);
  }
  g_unlink(path.c_str());
}

TEST(PpdMetaDump, PipelineWithMetaSourcePrintsOneValidLinePerBuffer) {
  const std::string path = tempPath("pipeline.jsonl");
  GstElement* pipeline = parseLaunch(
      "videotestsrc name=src num-buffers=25 ! video/x-raw,width=64,height=48 "
      "! ppdmetadump location=" + path + " ! fakesink");
  ASSERT_NE(pipeline, nullptr);
  GstElement* src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  GstPad* pad = gst_element_get_static_pad(src, "src");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, addMetasProbe, nullptr, nullptr);
  gst_object_unref(pad);
  gst_object_unref(src);
  PipelineResult r = runToEos(pipeline);
  gst_object_unref(pipeline);
  ASSERT_TRUE(r.eos) << r.error;

  auto lines = readLines(path);
  ASSERT_EQ(lines.size(), 25u);
  GstBuffer* ref = gst_buffer_new();
  addSampleMetas(ref, 2);
  for (const std::string& l : lines) {
    GstBuffer* parsed = gst_buffer_new();
    ASSERT_TRUE(ppd_buffer_add_metas_from_json(parsed, l.c_str(), nullptr)) << l;
    expectSameMetas(ref, parsed);
    gst_buffer_unref(parsed);
  }
  gst_buffer_unref(ref);
  g_unlink(path.c_str());
}

TEST(PpdMetaDump, UnwritableLocationIsAnElementError) {
  expectPipelineError("videotestsrc num-buffers=5 ! ppdmetadump location=/nonexistent-dir/x.jsonl ! fakesink",
                      "/nonexistent-dir/x.jsonl");
}
