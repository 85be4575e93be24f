/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdlibmeta.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace diary = ppd::diary;

gint64
ppd_diary_ns (GstClockTime t)
{
  return GST_CLOCK_TIME_IS_VALID (t) ? (gint64) t : diary::kNoTime;
}

GstClockTime
ppd_clock_time (double seconds)
{
  return seconds >= 0 ? GstClockTime (std::llround (seconds * GST_SECOND)) : GST_CLOCK_TIME_NONE;
}

/* An event's times: never before 0, rounded to the nanosecond. */
static GstClockTime
event_time (double seconds)
{
  return seconds <= 0 ? 0 : (GstClockTime) (seconds * GST_SECOND + 0.5);
}

/* Stream time of a running time, through the segment. */
static GstClockTime
stream_time (const GstSegment * seg, GstClockTime running)
{
  if (seg->format != GST_FORMAT_TIME)
    return GST_CLOCK_TIME_NONE;
  const GstClockTime pos = gst_segment_position_from_running_time (seg, GST_FORMAT_TIME, running);
  return GST_CLOCK_TIME_IS_VALID (pos) ?
      gst_segment_to_stream_time (seg, GST_FORMAT_TIME, pos) : GST_CLOCK_TIME_NONE;
}

/* The classes lib/ knows; none for any other number. */
static ppd::ObjectClass
lib_class (PpdObjectClass c)
{
  switch (c) {
    case PPD_OBJECT_CLASS_PEDESTRIAN:
      return ppd::ObjectClass::Pedestrian;
    case PPD_OBJECT_CLASS_VEHICLE:
      return ppd::ObjectClass::Vehicle;
    case PPD_OBJECT_CLASS_CYCLIST:
      return ppd::ObjectClass::Cyclist;
    default:
      return ppd::ObjectClass::None;
  }
}

bool
ppd_lib_road (const PpdEgoMotionMeta * ego, int w, int h, ppd::GroundPlane & road)
{
  const gdouble *hm = ego ? ppd_ego_motion_meta_get_homography (ego) : NULL;
  if (!hm)
    return false;
  road = ppd::GroundPlane (cv::Matx33d (hm)).scaled (
      cv::Size (ego->homography_width, ego->homography_height), cv::Size (w, h));
  return true;
}

ppd::det::Detection
ppd_lib_detection (const PpdObject & o)
{
  ppd::det::Detection d;
  d.box = cv::Rect2f (float (o.x), float (o.y), float (o.w), float (o.h));
  d.object_class = ppd::det::ObjectClass (o.object_class);
  d.vehicle_type = ppd::det::VehicleType (o.vehicle_type);
  d.score = o.score;
  d.has_ground = o.has_ground;
  d.ground = cv::Point2d (o.ground_x, o.ground_z);
  return d;
}

PpdObject
ppd_meta_object (const ppd::det::Detection & d, guint id, GQuark detector)
{
  PpdObject o = { };
  o.id = id;
  o.object_class = PpdObjectClass (d.object_class);
  o.vehicle_type = PpdVehicleType (d.vehicle_type);
  o.x = int (std::lround (d.box.x));
  o.y = int (std::lround (d.box.y));
  o.w = int (std::lround (d.box.width));
  o.h = int (std::lround (d.box.height));
  o.score = d.score;
  o.detector = detector;
  o.has_ground = d.has_ground;
  o.ground_x = d.ground.x;
  o.ground_z = d.ground.y;
  return o;
}

void
ppd_meta_set_ego_motion (PpdEgoMotionMeta * m, const ppd::odo::EgoMotion & e)
{
  m->valid = e.step.valid;
  m->x = e.x;
  m->y = e.y;
  m->z = e.z;
  m->yaw = e.yaw;
  m->pitch = e.pitch;
  m->roll = e.roll;
  m->speed = e.speed;
  m->accel_long = e.accel_long;
  m->accel_lat = e.accel_lat;
  m->yaw_rate = e.yaw_rate;
  m->inliers = guint (std::max (0, e.step.inliers));
  m->quality = e.quality;
}

ppd::track::EgoPose
ppd_lib_ego_pose (const PpdEgoMotionMeta & ego)
{
  ppd::track::EgoPose pose;
  pose.x = ego.x;
  pose.z = ego.z;
  pose.yaw = ego.yaw;
  pose.speed = ego.speed;
  pose.yaw_rate = ego.yaw_rate;
  return pose;
}

PpdTrack
ppd_meta_track (const ppd::track::TrackedObject & o, guint64 id_base)
{
  const double nan = std::numeric_limits<double>::quiet_NaN ();
  PpdTrack tr;
  ppd_track_init (&tr);
  tr.id = id_base + guint64 (o.id);
  tr.object_class = PpdObjectClass (o.object_class);
  tr.vehicle_type = PpdVehicleType (o.vehicle_type);
  tr.x = int (std::lround (o.box.x));
  tr.y = int (std::lround (o.box.y));
  tr.w = int (std::lround (o.box.width));
  tr.h = int (std::lround (o.box.height));
  tr.score = o.score;
  tr.state = PpdTrackState (o.state);
  tr.age = guint (o.age);
  tr.missed = guint (o.undetected);
  tr.first_seen = ppd_clock_time (o.first_seen);
  tr.last_seen = ppd_clock_time (o.last_seen);
  const ppd::track::GroundState & m = o.motion;
  tr.ego_x = o.has_motion ? m.ego[0] : nan;
  tr.ego_z = o.has_motion ? m.ego[1] : nan;
  tr.ego_vx = o.has_motion ? m.ego_velocity[0] : nan;
  tr.ego_vz = o.has_motion ? m.ego_velocity[1] : nan;
  tr.world_x = o.has_motion ? m.world[0] : nan;
  tr.world_z = o.has_motion ? m.world[1] : nan;
  tr.world_vx = o.has_motion ? m.world_velocity[0] : nan;
  tr.world_vz = o.has_motion ? m.world_velocity[1] : nan;
  return tr;
}

ppd::ev::TrackObs
ppd_lib_track_obs (const PpdTrack & t)
{
  ppd::ev::TrackObs o;
  o.id = t.id;
  o.cls = lib_class (t.object_class);
  o.x = t.ego_x;
  o.z = t.ego_z;
  o.vx = t.ego_vx;
  o.vz = t.ego_vz;
  o.world_x = t.world_x;
  o.world_z = t.world_z;
  o.predicted = t.state == PPD_TRACK_STATE_LOST;
  o.matched = t.missed == 0;
  o.box_w = t.w;
  o.box_h = t.h;
  return o;
}

std::vector < diary::TrackObservation >
ppd_diary_tracks (const PpdTracksMeta * tm)
{
  std::vector < diary::TrackObservation > out;
  for (guint i = 0; tm && i < tm->n_tracks; i++) {
    const PpdTrack & t = tm->tracks[i];
    diary::TrackObservation o;
    o.id = t.id;
    o.tentative = t.state == PPD_TRACK_STATE_TENTATIVE;
    o.object_class = ppd_object_class_get_nick (t.object_class);
    o.vehicle_type = ppd_vehicle_type_get_nick (t.vehicle_type);
    o.first_seen_ns = ppd_diary_ns (t.first_seen);
    o.last_seen_ns = ppd_diary_ns (t.last_seen);
    o.world_x = t.world_x;
    o.world_z = t.world_z;
    out.push_back (o);
  }
  return out;
}

ppd::ev::FrameObs
ppd_lib_frame_obs (int64_t index, double t, const PpdEgoMotionMeta & ego,
    const PpdTracksMeta * tracks)
{
  ppd::ev::FrameObs f;
  f.index = index;
  f.t = t;
  f.ego_valid = ego.valid;
  f.x = ego.x;
  f.z = ego.z;
  f.yaw = ego.yaw;
  f.speed = ego.speed;
  f.accel = ego.accel_long;
  f.yaw_rate = ego.yaw_rate;
  for (guint i = 0; tracks && i < tracks->n_tracks; i++)
    if (tracks->tracks[i].state != PPD_TRACK_STATE_TENTATIVE)
      f.tracks.push_back (ppd_lib_track_obs (tracks->tracks[i]));
  return f;
}

diary::Pose
ppd_diary_pose (const PpdEgoMotionMeta & ego)
{
  diary::Pose p;
  p.x = ego.x;
  p.z = ego.z;
  p.yaw = ego.yaw;
  p.speed = ego.speed;
  p.valid = ego.valid;
  return p;
}

PpdEvent
ppd_meta_event (const ppd::ev::Detection & d, const GstSegment * segment)
{
  PpdEvent e;
  ppd_event_init (&e);
  e.id = d.id;
  ppd_event_set_event_type_name (&e, d.event.c_str ());
  e.complete = TRUE;
  e.start_running_time = event_time (d.start);
  e.end_running_time = event_time (d.end);
  e.start_stream_time = stream_time (segment, e.start_running_time);
  e.end_stream_time = stream_time (segment, e.end_running_time);
  e.confidence = d.confidence;
  for (guint64 a : d.actors)
    ppd_event_add_actor (&e, a);
  e.cause = PpdObjectClass (d.cause);
  e.mean_speed = d.mean_speed;
  e.distance = d.distance;
  e.start_x = d.start_x;
  e.start_z = d.start_z;
  e.end_x = d.end_x;
  e.end_z = d.end_z;
  e.stop_distance = d.stop_distance;
  e.peak_deceleration = d.peak_deceleration;
  return e;
}

diary::Event
ppd_diary_event (const PpdEvent & p)
{
  diary::Event e;
  e.event_id = p.id;
  const gchar *type = ppd_event_get_event_type_name (&p);
  e.type = type ? type : "";
  e.complete = p.complete;
  e.start_running_ns = ppd_diary_ns (p.start_running_time);
  e.end_running_ns = ppd_diary_ns (p.end_running_time);
  e.start_stream_ns = ppd_diary_ns (p.start_stream_time);
  e.end_stream_ns = ppd_diary_ns (p.end_stream_time);
  e.confidence = p.confidence;
  e.cause = ppd_object_class_get_nick (p.cause);
  e.mean_speed = p.mean_speed;
  e.distance = p.distance;
  e.start_x = p.start_x;
  e.start_z = p.start_z;
  e.end_x = p.end_x;
  e.end_z = p.end_z;
  e.stop_distance = p.stop_distance;
  e.peak_deceleration = p.peak_deceleration;
  for (guint a = 0; a < p.n_actors && a < PPD_EVENT_MAX_ACTORS; a++)
    e.actors.push_back (p.actors[a]);
  return e;
}
