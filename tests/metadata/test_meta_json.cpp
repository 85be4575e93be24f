// JSON records: serialise then parse gives equal metas; bad text gives an error.
#include "meta_samples.hpp"

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <string>

using namespace ppd::test;

namespace {

struct Buffer {
  GstBuffer* b = gst_buffer_new();
  ~Buffer() { gst_buffer_unref(b); }
  operator GstBuffer*() const { return b; }
};

std::string take(gchar* s) {
  std::string r(s ? s : "");
  g_free(s);
  return r;
}

// Parses `json` onto a fresh buffer and checks it holds what `ref` holds.
void expectRoundTrip(GstBuffer* ref, const std::string& json) {
  Buffer parsed;
  GError* err = nullptr;
  ASSERT_TRUE(ppd_buffer_add_metas_from_json(parsed, json.c_str(), &err))
      << (err ? err->message : "") << "\n" << json.substr(0, 400);
  expectSameMetas(ref, parsed);
  // Writing the parsed metas again gives the same text: nothing drifts.
  EXPECT_EQ(take(ppd_buffer_metas_to_json(parsed)), take(ppd_buffer_metas_to_json(ref)));
}

}  // namespace

TEST(MetaJson, EveryMetaRoundTrips) {
  Buffer buf;
  addSampleMetas(buf, 3);
  expectRoundTrip(buf, take(ppd_buffer_metas_to_json(buf)));
}

TEST(MetaJson, EachMetaAloneRoundTrips) {
  Buffer buf;
  addSampleMetas(buf, 2);
  const std::string texts[] = {
      take(ppd_ego_motion_meta_to_json(ppd_buffer_get_ego_motion_meta(buf))),
      take(ppd_objects_meta_to_json(ppd_buffer_get_objects_meta(buf))),
      take(ppd_tracks_meta_to_json(ppd_buffer_get_tracks_meta(buf))),
      take(ppd_event_meta_to_json(ppd_buffer_get_event_meta(buf))),
  };
  Buffer all;
  for (const std::string& t : texts) {
    GError* err = nullptr;
    ASSERT_TRUE(ppd_buffer_add_metas_from_json(all, t.c_str(), &err)) << err->message;
  }
  expectSameMetas(buf, all);
}

TEST(MetaJson, EmptyMetasRoundTrip) {
  Buffer buf;
  ppd_buffer_add_ego_motion_meta(buf);
  ppd_buffer_add_objects_meta(buf);
  ppd_buffer_add_tracks_meta(buf);
  ppd_buffer_add_event_meta(buf);
  const std::string json = take(ppd_buffer_metas_to_json(buf));
  EXPECT_NE(json.find("\"objects\":[]"), std::string::npos) << json;
  expectRoundTrip(buf, json);

  // A buffer with no metas gives a record with none, and parses to none.
  Buffer bare, parsed;
  const std::string none = take(ppd_buffer_metas_to_json(bare));
  ASSERT_TRUE(ppd_buffer_add_metas_from_json(parsed, none.c_str(), nullptr));
  EXPECT_EQ(ppd_buffer_get_ego_motion_meta(parsed), nullptr);
  EXPECT_EQ(ppd_buffer_get_objects_meta(parsed), nullptr);
}

TEST(MetaJson, MaximalMetasRoundTrip) {
  Buffer buf;
  PpdEgoMotionMeta* ego = ppd_buffer_add_ego_motion_meta(buf);
  fillEgo(ego);
  ego->x = DBL_MAX;
  ego->z = -DBL_MAX;
  ego->yaw = DBL_MIN;
  ego->pitch = 4.9406564584124654e-324;  // smallest subnormal
  ego->speed = NAN;                         // unknown: written as null
  ego->inliers = G_MAXUINT;
  ego->homography_width = G_MAXUINT;

  PpdObjectsMeta* om = ppd_buffer_add_objects_meta(buf);
  for (guint i = 0; i < 2000; i++) {
    PpdObject o = sampleObject(i);
    if (i == 0) {
      o.x = G_MININT;
      o.y = G_MAXINT;
      o.score = FLT_MAX;
      o.id = G_MAXUINT;
      ppd_object_set_detector_name(&o, std::string(300, 'd').c_str());
    }
    ppd_objects_meta_add_object(om, &o);
  }
  PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(buf);
  for (guint i = 0; i < 500; i++) {
    PpdTrack t = sampleTrack(i);
    if (i == 0) {
      t.id = G_MAXUINT64;
      t.first_seen = G_MAXINT64;
      t.world_vz = -DBL_MAX;
    }
    ppd_tracks_meta_add_track(tm, &t);
  }
  PpdEventMeta* em = ppd_buffer_add_event_meta(buf);
  for (guint i = 0; i < 100; i++) {
    PpdEvent e = sampleEvent(i);
    e.n_actors = 0;
    for (guint a = 0; a < PPD_EVENT_MAX_ACTORS; a++) ASSERT_TRUE(ppd_event_add_actor(&e, G_MAXUINT64 - a));
    EXPECT_FALSE(ppd_event_add_actor(&e, 1));
    // A user-taught name with characters JSON must escape.
    ppd_event_set_event_type_name(&e, "harsh \"left\" turn \\ <script>\n\xc3\xa9");
    ppd_event_meta_add_event(em, &e);
  }
  expectRoundTrip(buf, take(ppd_buffer_metas_to_json(buf)));
}

TEST(MetaJson, MalformedTextIsAClearErrorAndAddsNothing) {
  struct Case {
    const char* json;
    gint code;
  };
  const Case cases[] = {
      {"", PPD_META_ERROR_SYNTAX},
      {"{", PPD_META_ERROR_SYNTAX},
      {"{\"version\":1,", PPD_META_ERROR_SYNTAX},
      {"\x01\x02\xff", PPD_META_ERROR_SYNTAX},
      {"[1,2,3]", PPD_META_ERROR_INVALID},
      {"42", PPD_META_ERROR_INVALID},
      {"{}", PPD_META_ERROR_VERSION},
      {"{\"version\":\"1\"}", PPD_META_ERROR_VERSION},
      {"{\"version\":2}", PPD_META_ERROR_VERSION},
      {"{\"version\":0}", PPD_META_ERROR_VERSION},
      {"{\"version\":1,\"ego_motion\":[]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"ego_motion\":{\"speed\":\"fast\"}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"ego_motion\":{\"valid\":1}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"ego_motion\":{\"homography\":[1,2,3]}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"ego_motion\":{\"inliers\":-1}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"ego_motion\":{\"inliers\":1.5}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"objects\":{}}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"objects\":[1]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"objects\":[{\"class\":\"dragon\"}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"objects\":[{\"x\":4294967296}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"objects\":[{\"score\":1e300}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"tracks\":[{\"state\":3}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"tracks\":[{\"first_seen\":-5}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"events\":[{\"actors\":[1,2,3,4,5]}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"events\":[{\"actors\":[\"a\"]}]}", PPD_META_ERROR_INVALID},
      {"{\"version\":1,\"events\":[{\"type\":null}]}", PPD_META_ERROR_INVALID},
      // A valid ego meta before an invalid event: all or nothing.
      {"{\"version\":1,\"ego_motion\":{\"speed\":3},\"events\":[{\"cause\":\"x\"}]}",
       PPD_META_ERROR_INVALID},
  };
  for (const Case& c : cases) {
    Buffer buf;
    GError* err = nullptr;
    EXPECT_FALSE(ppd_buffer_add_metas_from_json(buf, c.json, &err)) << c.json;
    ASSERT_NE(err, nullptr) << c.json;
    EXPECT_EQ(err->domain, PPD_META_ERROR) << c.json;
    EXPECT_EQ(err->code, c.code) << c.json << ": " << err->message;
    EXPECT_GT(std::string(err->message).size(), 10u);
    g_error_free(err);
    EXPECT_EQ(ppd_buffer_get_ego_motion_meta(buf), nullptr) << c.json;
    EXPECT_EQ(ppd_buffer_get_event_meta(buf), nullptr) << c.json;
  }
}

TEST(MetaJson, UnknownKeysAndMissingFieldsAreTolerated) {
  Buffer buf;
  GError* err = nullptr;
  ASSERT_TRUE(ppd_buffer_add_metas_from_json(
      buf, "{\"version\":1,\"future\":true,\"tracks\":[{\"id\":5,\"colour\":\"red\"}]}", &err));
  PpdTracksMeta* tm = ppd_buffer_get_tracks_meta(buf);
  ASSERT_NE(tm, nullptr);
  ASSERT_EQ(tm->n_tracks, 1u);
  EXPECT_EQ(tm->tracks[0].id, 5u);
  EXPECT_EQ(tm->tracks[0].first_seen, GST_CLOCK_TIME_NONE);  // the default of ppd_track_init
}

TEST(EgoMotionMeta, ImageToGroundFollowsFrameScaling) {
  Buffer buf;
  PpdEgoMotionMeta* m = ppd_buffer_add_ego_motion_meta(buf);
  double x, z;
  EXPECT_FALSE(ppd_ego_motion_meta_image_to_ground(m, 10, 10, 640, 480, &x, &z));
  // Camera 1.5 m up, level, f = 500 px at 640x480: the point 10 m ahead is seen
  // at row 240 + 500 * 1.5 / 10 = 315.
  const double f = 500, cx = 320, cy = 240, h = 1.5;
  // ground->image = K [[1,0,0],[0,0,h],[0,1,0]]; its inverse, written out:
  const double g2i[9] = {f, cx, 0, 0, cy, f * h, 0, 1, 0};
  double inv[9];
  {
    const double* a = g2i;
    const double det = a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
                       a[2] * (a[3] * a[7] - a[4] * a[6]);
    inv[0] = (a[4] * a[8] - a[5] * a[7]) / det;
    inv[1] = (a[2] * a[7] - a[1] * a[8]) / det;
    inv[2] = (a[1] * a[5] - a[2] * a[4]) / det;
    inv[3] = (a[5] * a[6] - a[3] * a[8]) / det;
    inv[4] = (a[0] * a[8] - a[2] * a[6]) / det;
    inv[5] = (a[2] * a[3] - a[0] * a[5]) / det;
    inv[6] = (a[3] * a[7] - a[4] * a[6]) / det;
    inv[7] = (a[1] * a[6] - a[0] * a[7]) / det;
    inv[8] = (a[0] * a[4] - a[1] * a[3]) / det;
  }
  ppd_ego_motion_meta_set_homography(m, inv, 640, 480);
  ASSERT_TRUE(ppd_ego_motion_meta_image_to_ground(m, 320, 315, 640, 480, &x, &z));
  EXPECT_NEAR(x, 0.0, 1e-9);
  EXPECT_NEAR(z, 10.0, 1e-9);
  // The same place in a frame scaled to 320x240.
  ASSERT_TRUE(ppd_ego_motion_meta_image_to_ground(m, 160, 157.5, 320, 240, &x, &z));
  EXPECT_NEAR(z, 10.0, 1e-9);
  // Above the horizon: nothing.
  EXPECT_FALSE(ppd_ego_motion_meta_image_to_ground(m, 320, 200, 640, 480, &x, &z));
}

// The ppd-event structure ppdevents posts, read back as a PpdEvent and
// written as one event's JSON object: the fields a consumer of either sees.
TEST(MetaJson, AnEventStructureIsReadAndOneEventWritten) {
  GstStructure* s = gst_structure_new("ppd-event", "id", G_TYPE_UINT64, G_GUINT64_CONSTANT(7), "type", G_TYPE_STRING,
                                      "sudden-stop-pedestrian", "start", G_TYPE_UINT64, 2 * GST_SECOND, "end",
                                      G_TYPE_UINT64, 5 * GST_SECOND, "confidence", G_TYPE_DOUBLE, 0.75, "cause",
                                      G_TYPE_STRING, "pedestrian", "stop-distance", G_TYPE_DOUBLE, 9.5, NULL);
  GValue actors = G_VALUE_INIT;
  gst_value_array_init(&actors, 1);
  GValue a = G_VALUE_INIT;
  g_value_init(&a, G_TYPE_UINT64);
  g_value_set_uint64(&a, 42);
  gst_value_array_append_and_take_value(&actors, &a);
  gst_structure_take_value(s, "actors", &actors);
  PpdEvent e;
  ASSERT_TRUE(ppd_event_from_structure(s, &e));
  EXPECT_EQ(e.id, 7u);
  EXPECT_STREQ(ppd_event_get_event_type_name(&e), "sudden-stop-pedestrian");
  EXPECT_TRUE(e.complete) << "ppdevents posts an event once, final";
  EXPECT_EQ(e.start_running_time, 2 * GST_SECOND);
  EXPECT_EQ(e.end_stream_time, GST_CLOCK_TIME_NONE) << "not in the structure: unknown";
  EXPECT_EQ(e.cause, PPD_OBJECT_CLASS_PEDESTRIAN);
  ASSERT_EQ(e.n_actors, 1u);
  EXPECT_EQ(e.actors[0], 42u);
  const std::string json = take(ppd_event_to_json(&e));
  EXPECT_EQ(json.rfind("{\"id\":7,\"type\":\"sudden-stop-pedestrian\",\"complete\":true,", 0), 0u) << json;
  EXPECT_NE(json.find("\"cause\":\"pedestrian\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"actors\":[42]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"end_stream_time\":null"), std::string::npos) << json;
  gst_structure_set_name(s, "ppd-gap");
  EXPECT_FALSE(ppd_event_from_structure(s, &e)) << "another structure";
  gst_structure_free(s);
}
