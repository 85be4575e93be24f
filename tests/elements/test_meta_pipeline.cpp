// The ppd metas survive the stock elements a user puts between ppd elements:
// a real colour conversion, a 2x downscale, a tee and queues.
#include "meta_samples.hpp"
#include "pipeline.hpp"

#include <gst/video/video.h>

#include <mutex>
#include <vector>

using namespace ppd::test;

namespace {

GstPadProbeReturn addMetasProbe(GstPad*, GstPadProbeInfo* info, gpointer) {
  GstBuffer* buf = gst_buffer_make_writable(GST_PAD_PROBE_INFO_BUFFER(info));
  GST_PAD_PROBE_INFO_DATA(info) = buf;
  addSampleMetas(buf, 3);
  PpdObjectsMeta* om = ppd_buffer_get_objects_meta(buf);
  PpdTracksMeta* tm = ppd_buffer_get_tracks_meta(buf);
  ppd_buffer_add_objects_roi_metas(buf, om);
  ppd_buffer_add_tracks_roi_metas(buf, tm);
  return GST_PAD_PROBE_OK;
}

struct Seen {
  std::mutex lock;
  std::vector<GstBuffer*> buffers;
  ~Seen() {
    for (GstBuffer* b : buffers) gst_buffer_unref(b);
  }
};

GstPadProbeReturn keepProbe(GstPad*, GstPadProbeInfo* info, gpointer user_data) {
  auto* seen = static_cast<Seen*>(user_data);
  std::lock_guard<std::mutex> g(seen->lock);
  seen->buffers.push_back(gst_buffer_ref(GST_PAD_PROBE_INFO_BUFFER(info)));
  return GST_PAD_PROBE_OK;
}

void addProbe(GstElement* pipeline, const char* element, const char* pad, GstPadProbeCallback cb,
              gpointer data) {
  GstElement* e = gst_bin_get_by_name(GST_BIN(pipeline), element);
  ASSERT_NE(e, nullptr) << element;
  GstPad* p = gst_element_get_static_pad(e, pad);
  gst_pad_add_probe(p, GST_PAD_PROBE_TYPE_BUFFER, cb, data, nullptr);
  gst_object_unref(p);
  gst_object_unref(e);
}

std::vector<GstVideoRegionOfInterestMeta*> rois(GstBuffer* b) {
  std::vector<GstVideoRegionOfInterestMeta*> r;
  gpointer state = nullptr;
  while (GstMeta* m = gst_buffer_iterate_meta_filtered(b, &state,
                                                       GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))
    r.push_back(reinterpret_cast<GstVideoRegionOfInterestMeta*>(m));
  return r;
}

}  // namespace

TEST(MetaPipeline, MetasSurviveConvertScaleTeeQueue) {
  GstElement* pipeline = parseLaunch(
      "videotestsrc name=src num-buffers=5 ! video/x-raw,format=I420,width=640,height=480 "
      "! videoconvert ! video/x-raw,format=RGBA "
      "! videoscale ! video/x-raw,width=320,height=240 ! tee name=t "
      "t. ! queue ! fakesink name=sink_a "
      "t. ! queue ! fakesink name=sink_b");
  ASSERT_NE(pipeline, nullptr);
  Seen a, b;
  addProbe(pipeline, "src", "src", addMetasProbe, nullptr);
  addProbe(pipeline, "sink_a", "sink", keepProbe, &a);
  addProbe(pipeline, "sink_b", "sink", keepProbe, &b);
  PipelineResult r = runToEos(pipeline);
  gst_object_unref(pipeline);
  ASSERT_TRUE(r.eos) << r.error;

  GstBuffer* ref = gst_buffer_new();
  addSampleMetas(ref, 3);
  for (Seen* seen : {&a, &b}) {
    ASSERT_EQ(seen->buffers.size(), 5u);
    for (GstBuffer* buf : seen->buffers) {
      // Every field equal but the boxes, which are halved.
      expectSameMetas(ref, buf, 0.5);
      // The region-of-interest copies are there for stock tools, halved too.
      auto regions = rois(buf);
      ASSERT_EQ(regions.size(), 6u);
      PpdObjectsMeta* om = ppd_buffer_get_objects_meta(ref);
      EXPECT_EQ(regions[0]->x, guint(om->objects[0].x / 2));
      EXPECT_EQ(regions[0]->w, guint(om->objects[0].w / 2));
      EXPECT_STREQ(g_quark_to_string(regions[0]->roi_type), "pedestrian");
    }
  }
  gst_buffer_unref(ref);
}

TEST(MetaPipeline, CopyKeepsEveryMeta) {
  GstBuffer* buf = gst_buffer_new_allocate(nullptr, 16, nullptr);
  addSampleMetas(buf, 4);
  GstBuffer* copy = gst_buffer_copy_deep(buf);
  expectSameMetas(buf, copy);
  gst_buffer_unref(copy);
  gst_buffer_unref(buf);
}
