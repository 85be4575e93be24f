// Frames as the chain's elements leave them, without a pipeline before
// them: a buffer with the ego motion ppdodometry attaches and the tracks
// ppdtrack attaches, built from the events library's observed frames (a
// scenario run through the noise model), for elements after ppdtrack.
#pragma once

#include "ppd/eval/sim_input.hpp"

#include <ppd/ppdmeta.h>

#include <gst/gst.h>

#include <cmath>

namespace ppd::test {

// A frame with an ego pose (10 frames a second).
inline GstBuffer* egoBuffer(double t, double x, double z, double speed) {
  GstBuffer* b = gst_buffer_new_allocate(nullptr, 64, nullptr);
  GST_BUFFER_PTS(b) = GstClockTime(std::llround(t * GST_SECOND));
  GST_BUFFER_DURATION(b) = GST_SECOND / 10;
  PpdEgoMotionMeta* e = ppd_buffer_add_ego_motion_meta(b);
  e->valid = TRUE;
  e->x = x;
  e->z = z;
  e->speed = speed;
  return b;
}

// An event as ppdevents puts it in a PpdEventMeta, from `start` to `end` s.
inline PpdEvent ppdEvent(guint64 id, const char* type, double start, double end, gboolean complete) {
  PpdEvent e;
  ppd_event_init(&e);
  e.id = id;
  ppd_event_set_event_type_name(&e, type);
  e.complete = complete;
  e.start_running_time = e.start_stream_time = GstClockTime(start * GST_SECOND);
  e.end_running_time = e.end_stream_time = GstClockTime(end * GST_SECOND);
  e.confidence = 0.8;
  e.mean_speed = 10;
  return e;
}

// One observed frame: its ego motion and its confirmed tracks (with their
// boxes' size and whether a detection was matched, when the observation
// has them).
inline GstBuffer* observedBuffer(const ev::FrameObs& f) {
  GstBuffer* b = egoBuffer(f.t, f.x, f.z, f.speed);
  PpdEgoMotionMeta* e = ppd_buffer_get_ego_motion_meta(b);
  e->yaw = f.yaw;
  e->accel_long = f.accel;
  e->yaw_rate = f.yaw_rate;
  PpdTracksMeta* tm = ppd_buffer_add_tracks_meta(b);
  for (const ev::TrackObs& o : f.tracks) {
    PpdTrack t;
    ppd_track_init(&t);
    t.id = o.id;
    t.object_class = o.cls == ev::ObjectClass::Pedestrian ? PPD_OBJECT_CLASS_PEDESTRIAN : PPD_OBJECT_CLASS_VEHICLE;
    t.state = PPD_TRACK_STATE_CONFIRMED;
    t.ego_x = o.x;
    t.ego_z = o.z;
    t.ego_vx = o.vx;
    t.ego_vz = o.vz;
    t.world_x = o.world_x;
    t.world_z = o.world_z;
    t.w = gint(std::lround(o.box_w));
    t.h = gint(std::lround(o.box_h));
    t.missed = o.matched ? 0 : 1;
    ppd_tracks_meta_add_track(tm, &t);
  }
  return b;
}

}  // namespace ppd::test
