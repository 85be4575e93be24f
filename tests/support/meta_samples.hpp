// Sample metas and field-by-field comparison, shared by the metadata tests.
#pragma once

#include <ppd/ppdmeta.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <set>
#include <string>

namespace ppd::test {

// Doubles equal bit for bit, except that any NaN equals any NaN.
inline bool sameDouble(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

inline void expectEqual(const PpdEgoMotionMeta& a, const PpdEgoMotionMeta& b) {
  EXPECT_EQ(a.valid, b.valid);
  for (auto [x, y] : {std::pair{a.x, b.x}, {a.y, b.y}, {a.z, b.z}, {a.yaw, b.yaw}, {a.pitch, b.pitch}, {a.roll, b.roll},
                      {a.speed, b.speed}, {a.accel_long, b.accel_long},
                      {a.accel_lat, b.accel_lat}, {a.yaw_rate, b.yaw_rate},
                      {a.quality, b.quality}})
    EXPECT_TRUE(sameDouble(x, y)) << x << " vs " << y;
  EXPECT_EQ(a.inliers, b.inliers);
  for (int i = 0; i < 9; i++) EXPECT_TRUE(sameDouble(a.homography[i], b.homography[i]));
  EXPECT_EQ(a.homography_width, b.homography_width);
  EXPECT_EQ(a.homography_height, b.homography_height);
}

// Boxes may be compared scaled: scale 1 for a copy, 0.5 after a 2x downscale.
inline void expectEqual(const PpdObject& a, const PpdObject& b, double box_scale = 1.0) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.object_class, b.object_class);
  EXPECT_EQ(a.vehicle_type, b.vehicle_type);
  EXPECT_EQ(std::lround(a.x * box_scale), b.x);
  EXPECT_EQ(std::lround(a.y * box_scale), b.y);
  EXPECT_EQ(std::lround(a.w * box_scale), b.w);
  EXPECT_EQ(std::lround(a.h * box_scale), b.h);
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.detector, b.detector);
  EXPECT_EQ(a.has_ground, b.has_ground);
  EXPECT_TRUE(sameDouble(a.ground_x, b.ground_x));
  EXPECT_TRUE(sameDouble(a.ground_z, b.ground_z));
}

inline void expectEqual(const PpdTrack& a, const PpdTrack& b, double box_scale = 1.0) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.object_class, b.object_class);
  EXPECT_EQ(a.vehicle_type, b.vehicle_type);
  EXPECT_EQ(std::lround(a.x * box_scale), b.x);
  EXPECT_EQ(std::lround(a.y * box_scale), b.y);
  EXPECT_EQ(std::lround(a.w * box_scale), b.w);
  EXPECT_EQ(std::lround(a.h * box_scale), b.h);
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.age, b.age);
  EXPECT_EQ(a.missed, b.missed);
  EXPECT_EQ(a.first_seen, b.first_seen);
  EXPECT_EQ(a.last_seen, b.last_seen);
  for (auto [x, y] : {std::pair{a.ego_x, b.ego_x}, {a.ego_z, b.ego_z}, {a.ego_vx, b.ego_vx},
                      {a.ego_vz, b.ego_vz}, {a.world_x, b.world_x}, {a.world_z, b.world_z},
                      {a.world_vx, b.world_vx}, {a.world_vz, b.world_vz}})
    EXPECT_TRUE(sameDouble(x, y)) << x << " vs " << y;
}

inline void expectEqual(const PpdEvent& a, const PpdEvent& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.event_type, b.event_type);
  EXPECT_EQ(a.complete, b.complete);
  EXPECT_EQ(a.start_running_time, b.start_running_time);
  EXPECT_EQ(a.end_running_time, b.end_running_time);
  EXPECT_EQ(a.start_stream_time, b.start_stream_time);
  EXPECT_EQ(a.end_stream_time, b.end_stream_time);
  ASSERT_EQ(a.n_actors, b.n_actors);
  for (guint i = 0; i < a.n_actors; i++) EXPECT_EQ(a.actors[i], b.actors[i]);
  EXPECT_EQ(a.cause, b.cause);
  for (auto [x, y] : {std::pair{a.confidence, b.confidence}, {a.mean_speed, b.mean_speed},
                      {a.distance, b.distance}, {a.start_x, b.start_x},
                      {a.start_z, b.start_z}, {a.end_x, b.end_x}, {a.end_z, b.end_z},
                      {a.stop_distance, b.stop_distance},
                      {a.peak_deceleration, b.peak_deceleration}})
    EXPECT_TRUE(sameDouble(x, y)) << x << " vs " << y;
}

inline void fillEgo(PpdEgoMotionMeta* m) {
  m->valid = TRUE;
  m->x = 1.25;
  m->y = -0.375;
  m->z = 104.5;
  m->yaw = -0.0312;
  m->pitch = 0.0021;
  m->roll = -0.0007;
  m->speed = 13.9;
  m->accel_long = -4.2;
  m->accel_lat = 0.35;
  m->yaw_rate = 0.011;
  m->inliers = 412;
  m->quality = 0.93;
  const double h[9] = {0.0021, 0, -1.344, 0, 0.0003, 0.7, 0, 0.0015, -0.3};
  ppd_ego_motion_meta_set_homography(m, h, 640, 480);
}

// Objects and tracks with even box coordinates, so a 2x downscale is exact.
inline PpdObject sampleObject(guint i) {
  PpdObject o{};
  o.id = i;
  o.object_class = (i % 3 == 0) ? PPD_OBJECT_CLASS_PEDESTRIAN
                 : (i % 3 == 1) ? PPD_OBJECT_CLASS_VEHICLE : PPD_OBJECT_CLASS_CYCLIST;
  o.vehicle_type = o.object_class == PPD_OBJECT_CLASS_VEHICLE ? PPD_VEHICLE_TYPE_TRUCK
                                                              : PPD_VEHICLE_TYPE_NONE;
  o.x = 20 + 40 * gint(i);
  o.y = 200 + 2 * gint(i);
  o.w = 60;
  o.h = 120;
  o.score = 0.5f + 0.01f * i;
  ppd_object_set_detector_name(&o, "hog-daimler");
  o.has_ground = TRUE;
  o.ground_x = -2.5 + i;
  o.ground_z = 12.0 + 0.5 * i;
  return o;
}

// What passed a point of a pipeline: the buffers, those with the ego
// motion and the tracks the analysis attaches, and the event types named.
// Counted from the streaming thread.
struct AnalysedFrames {
  std::mutex lock;
  int buffers = 0, with_ego = 0, with_tracks = 0;
  std::set<std::string> events;

  void count(GstBuffer* b) {
    std::lock_guard<std::mutex> g(lock);
    buffers++;
    with_ego += ppd_buffer_get_ego_motion_meta(b) != nullptr;
    with_tracks += ppd_buffer_get_tracks_meta(b) != nullptr;
    if (PpdEventMeta* em = ppd_buffer_get_event_meta(b))
      for (guint i = 0; i < em->n_events; i++) events.insert(ppd_event_get_event_type_name(&em->events[i]));
  }
};

// `n` buffers passed, every one with both metas.
inline void expectAllAnalysed(const AnalysedFrames& seen, int n) {
  EXPECT_EQ(seen.buffers, n);
  EXPECT_EQ(seen.with_ego, n);
  EXPECT_EQ(seen.with_tracks, n);
}

// A confirmed track of `cls`, as ppdtrack reports one; the rest as
// ppd_track_init() leaves it.
inline PpdTrack confirmedTrack(guint64 id, PpdObjectClass cls) {
  PpdTrack t;
  ppd_track_init(&t);
  t.id = id;
  t.object_class = cls;
  t.state = PPD_TRACK_STATE_CONFIRMED;
  return t;
}

inline PpdTrack sampleTrack(guint i) {
  PpdTrack t;
  ppd_track_init(&t);
  t.id = 1000 + i;
  t.object_class = PPD_OBJECT_CLASS_VEHICLE;
  t.vehicle_type = PPD_VEHICLE_TYPE_CAR;
  t.x = 100 + 10 * gint(i);
  t.y = 240;
  t.w = 80;
  t.h = 64;
  t.score = 0.875f;
  t.state = i % 2 ? PPD_TRACK_STATE_LOST : PPD_TRACK_STATE_CONFIRMED;
  t.age = 30 + i;
  t.missed = i % 2 ? 3 : 0;
  t.first_seen = 1000000000ull;
  t.last_seen = i % 2 ? GST_CLOCK_TIME_NONE : 2000000000ull;
  t.ego_x = 3.5;
  t.ego_z = 20.0 + i;
  t.ego_vx = 0.1;
  t.ego_vz = -2.0;
  t.world_x = 4.0;
  t.world_z = 140.0 + i;
  t.world_vx = 0.2;
  t.world_vz = 12.0;
  return t;
}

inline PpdEvent sampleEvent(guint i) {
  PpdEvent e;
  ppd_event_init(&e);
  e.id = 7 + i;
  ppd_event_set_event_type_name(&e, i % 2 ? "sudden-stop" : "overtake");
  e.complete = i % 2;
  e.start_running_time = 61000000000ull;
  e.end_running_time = 64500000000ull;
  e.start_stream_time = 1000000000ull;
  e.end_stream_time = 4500000000ull;
  e.confidence = 0.87;
  ppd_event_add_actor(&e, 1001);
  ppd_event_add_actor(&e, 1002 + i);
  e.cause = i % 2 ? PPD_OBJECT_CLASS_PEDESTRIAN : PPD_OBJECT_CLASS_VEHICLE;
  e.mean_speed = 12.5;
  e.distance = 43.75;
  e.start_x = 1.0;
  e.start_z = 200.0;
  e.end_x = 1.5;
  e.end_z = 243.0;
  e.stop_distance = i % 2 ? 9.5 : 0.0;
  e.peak_deceleration = i % 2 ? 5.1 : 0.0;
  return e;
}

// Adds one meta of each kind with n records each.
inline void addSampleMetas(GstBuffer* buf, guint n = 3) {
  fillEgo(ppd_buffer_add_ego_motion_meta(buf));
  PpdObjectsMeta* om = ppd_buffer_add_objects_meta(buf);
  for (guint i = 0; i < n; i++) {
    PpdObject o = sampleObject(i);
    ppd_objects_meta_add_object(om, &o);
  }
  PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(buf);
  for (guint i = 0; i < n; i++) {
    PpdTrack t = sampleTrack(i);
    ppd_tracks_meta_add_track(tm, &t);
  }
  PpdEventMeta* em = ppd_buffer_add_event_meta(buf);
  for (guint i = 0; i < n; i++) {
    PpdEvent e = sampleEvent(i);
    ppd_event_meta_add_event(em, &e);
  }
}

// Both metas or neither, with as many records, each equal (`extra`: what
// expectEqual takes besides, the box scale).
template <typename Meta, typename Record, typename... Extra>
inline void expectSameRecords(const Meta* a, const Meta* b, guint Meta::*count, Record* Meta::*records,
                              Extra... extra) {
  ASSERT_EQ(a == nullptr, b == nullptr);
  if (!a) return;
  ASSERT_EQ(a->*count, b->*count);
  for (guint i = 0; i < a->*count; i++) expectEqual((a->*records)[i], (b->*records)[i], extra...);
}

// Every meta of `a` is on `b` with equal fields; boxes of b scaled by box_scale.
inline void expectSameMetas(GstBuffer* a, GstBuffer* b, double box_scale = 1.0) {
  PpdEgoMotionMeta* ea = ppd_buffer_get_ego_motion_meta(a);
  PpdEgoMotionMeta* eb = ppd_buffer_get_ego_motion_meta(b);
  ASSERT_EQ(ea == nullptr, eb == nullptr);
  if (ea) expectEqual(*ea, *eb);

  expectSameRecords(ppd_buffer_get_objects_meta(a), ppd_buffer_get_objects_meta(b), &PpdObjectsMeta::n_objects,
                    &PpdObjectsMeta::objects, box_scale);
  expectSameRecords(ppd_buffer_get_tracks_meta(a), ppd_buffer_get_tracks_meta(b), &PpdTracksMeta::n_tracks,
                    &PpdTracksMeta::tracks, box_scale);
  expectSameRecords(ppd_buffer_get_event_meta(a), ppd_buffer_get_event_meta(b), &PpdEventMeta::n_events,
                    &PpdEventMeta::events);
}

}  // namespace ppd::test
