// The ppd-event, ppd-clip and ppd-gap structures: what the builders write
// the parsers read back, and the older forms are still read.
#include "meta_samples.hpp"

#include <ppd/ppdgap.h>
#include <ppd/ppdmeta.h>

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cstring>

TEST(SideChannels, EventRoundTrip) {
  for (guint i = 0; i < 2; i++) {  // an incomplete event, then a complete one
    const PpdEvent e = ppd::test::sampleEvent(i);
    GstStructure* s = ppd_event_to_structure(&e);
    ASSERT_NE(s, nullptr);
    EXPECT_TRUE(gst_structure_has_name(s, PPD_EVENT_NAME));
    EXPECT_STREQ(gst_structure_get_string(s, "cause"), i ? "pedestrian" : "vehicle") << "the GEnum's nick";
    EXPECT_EQ(gst_structure_has_field(s, "complete"), !e.complete) << "complete is the default";
    PpdEvent back;
    ASSERT_TRUE(ppd_event_from_structure(s, &back));
    ppd::test::expectEqual(e, back);
    EXPECT_EQ(0, std::memcmp(&e, &back, sizeof e)) << gst_structure_to_string(s);
    gst_structure_free(s);
  }
}

TEST(SideChannels, EventParserRefusesOtherStructures) {
  PpdEvent e;
  GstStructure* s = gst_structure_new("ppd-clip", "id", G_TYPE_UINT64, guint64(1), "type", G_TYPE_STRING,
                                      "overtake", nullptr);
  EXPECT_FALSE(ppd_event_from_structure(s, &e));
  gst_structure_free(s);
  s = gst_structure_new("ppd-event", "type", G_TYPE_STRING, "overtake", nullptr);
  EXPECT_FALSE(ppd_event_from_structure(s, &e)) << "no id";
  gst_structure_free(s);
}

TEST(SideChannels, ClipRoundTrip) {
  PpdClip c;
  ppd_clip_init(&c);
  c.path = "clips/drive-3.webm";
  c.start_running_time = 10 * GST_SECOND;
  c.end_running_time = 25 * GST_SECOND;
  c.start_stream_time = 1 * GST_SECOND;
  c.end_stream_time = 16 * GST_SECOND;
  c.frames = 450;
  c.bytes = 123456;
  c.pre_roll_short = TRUE;
  c.post_roll_short = FALSE;
  c.replaces = TRUE;
  const guint64 ids[] = {3, 4, 9};
  GstStructure* s = ppd_clip_structure_new(&c, ids, 3);
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(gst_structure_has_name(s, PPD_CLIP_NAME));
  guint64 duration = 0;
  EXPECT_TRUE(gst_structure_get_uint64(s, "duration", &duration));
  EXPECT_EQ(duration, 15 * GST_SECOND);
  PpdClip back;
  ASSERT_TRUE(ppd_clip_from_structure(s, &back));
  EXPECT_STREQ(back.path, c.path);
  EXPECT_EQ(back.start_running_time, c.start_running_time);
  EXPECT_EQ(back.end_running_time, c.end_running_time);
  EXPECT_EQ(back.start_stream_time, c.start_stream_time);
  EXPECT_EQ(back.end_stream_time, c.end_stream_time);
  EXPECT_EQ(back.frames, c.frames);
  EXPECT_EQ(back.bytes, c.bytes);
  EXPECT_EQ(back.pre_roll_short, c.pre_roll_short);
  EXPECT_EQ(back.post_roll_short, c.post_roll_short);
  EXPECT_EQ(back.replaces, c.replaces);
  ASSERT_EQ(ppd_clip_structure_get_n_event_ids(s), 3u);
  for (guint i = 0; i < 3; i++) EXPECT_EQ(ppd_clip_structure_get_event_id(s, i), ids[i]);
  EXPECT_EQ(ppd_clip_structure_get_event_id(s, 3), 0u) << "past the end";
  gst_structure_free(s);
}

TEST(SideChannels, ClipParserReadsTheDiarysFirstForm) {
  // ppddiarysink's documented event: event-id and location.
  GstStructure* s = gst_structure_new("ppd-clip", "event-id", G_TYPE_UINT64, guint64(5), "location",
                                      G_TYPE_STRING, "clips/5.webm", "stream-start", G_TYPE_UINT64,
                                      guint64(GST_SECOND), "stream-end", G_TYPE_UINT64, guint64(4 * GST_SECOND),
                                      nullptr);
  PpdClip c;
  ASSERT_TRUE(ppd_clip_from_structure(s, &c));
  EXPECT_STREQ(c.path, "clips/5.webm");
  EXPECT_EQ(c.start_stream_time, GST_SECOND);
  EXPECT_EQ(c.end_stream_time, 4 * GST_SECOND);
  EXPECT_EQ(c.start_running_time, GST_CLOCK_TIME_NONE);
  ASSERT_EQ(ppd_clip_structure_get_n_event_ids(s), 1u);
  EXPECT_EQ(ppd_clip_structure_get_event_id(s, 0), 5u);
  gst_structure_free(s);
}

TEST(SideChannels, GapRoundTripAsEventAndMessage) {
  GstStructure* s = ppd_gap_structure_new(3 * GST_SECOND, 8 * GST_SECOND, PPD_GAP_REASON_SCENE_CUT);
  GstClockTime lost = 0, resumed = 0;
  const gchar* reason = nullptr;
  ASSERT_TRUE(ppd_gap_from_structure(s, &lost, &resumed, &reason));
  EXPECT_EQ(lost, 3 * GST_SECOND);
  EXPECT_EQ(resumed, 8 * GST_SECOND);
  EXPECT_STREQ(reason, PPD_GAP_REASON_SCENE_CUT);
  GstEvent* ev = gst_event_new_custom(GST_EVENT_CUSTOM_DOWNSTREAM, s);
  reason = nullptr;
  EXPECT_TRUE(ppd_gap_event_parse(ev, &lost, nullptr, &reason));
  EXPECT_STREQ(reason, PPD_GAP_REASON_SCENE_CUT);
  gst_event_unref(ev);
  GstEvent* upstream = gst_event_new_custom(GST_EVENT_CUSTOM_UPSTREAM, ppd_gap_structure_new(0, 1, nullptr));
  EXPECT_FALSE(ppd_gap_event_parse(upstream, nullptr, nullptr, nullptr)) << "downstream only";
  gst_event_unref(upstream);
  GstStructure* bare = gst_structure_new_empty("ppd-gap");
  ASSERT_TRUE(ppd_gap_from_structure(bare, &lost, &resumed, &reason));
  EXPECT_EQ(lost, GST_CLOCK_TIME_NONE);
  EXPECT_EQ(resumed, GST_CLOCK_TIME_NONE);
  EXPECT_EQ(reason, nullptr);
  gst_structure_free(bare);
}

TEST(SideChannels, VocabularyNicks) {
  EXPECT_STREQ(ppd_object_class_get_nick(PPD_OBJECT_CLASS_CYCLIST), "cyclist");
  EXPECT_STREQ(ppd_object_class_get_nick(PpdObjectClass(77)), "none");
  EXPECT_EQ(ppd_object_class_from_nick("vehicle"), PPD_OBJECT_CLASS_VEHICLE);
  EXPECT_EQ(ppd_object_class_from_nick("tractor"), PPD_OBJECT_CLASS_NONE);
  EXPECT_EQ(ppd_object_class_from_nick(nullptr), PPD_OBJECT_CLASS_NONE);
  EXPECT_STREQ(ppd_vehicle_type_get_nick(PPD_VEHICLE_TYPE_TRUCK), "truck");
}
