/* PpdTracksMeta: the object tracks alive at one frame.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>
#include <ppd/ppdmetatypes.h>

G_BEGIN_DECLS

#define PPD_TRACKS_META_API_TYPE (ppd_tracks_meta_api_get_type ())
#define PPD_TRACKS_META_INFO (ppd_tracks_meta_get_info ())

/**
 * PpdTrack:
 * @id: identity of the track, unique within a drive
 * @object_class: what is tracked
 * @vehicle_type: subtype when @object_class is %PPD_OBJECT_CLASS_VEHICLE
 * @x: left edge of the box in this frame, pixels
 * @y: top edge of the box, pixels
 * @w: box width, pixels; 0 when the track is out of the picture
 * @h: box height, pixels
 * @score: confidence that the track is a real object, 0 to 1
 * @state: life-cycle state
 * @age: frames since the track was created
 * @missed: consecutive frames without a matching detection
 * @first_seen: running time of the first detection, or %GST_CLOCK_TIME_NONE
 * @last_seen: running time of the latest detection, or %GST_CLOCK_TIME_NONE
 * @ego_x: lateral position relative to the ego car, metres
 * @ego_z: forward position relative to the ego car, metres
 * @ego_vx: lateral velocity relative to the ego car, m/s
 * @ego_vz: forward velocity relative to the ego car, m/s
 * @world_x: lateral position in the drive frame (the ego pose at the drive start), metres
 * @world_z: forward position in the drive frame, metres
 * @world_vx: velocity over the ground along the drive frame's x, m/s
 * @world_vz: velocity over the ground along the drive frame's z, m/s
 *
 * One track. Shaped after GStreamer 1.24's tracking analytics record
 * (tracking id, first seen, last seen, lost) joined with an object-detection
 * record, so that a port is mechanical.
 */
typedef struct {
  guint64 id;
  PpdObjectClass object_class;
  PpdVehicleType vehicle_type;
  gint x;
  gint y;
  gint w;
  gint h;
  gfloat score;
  PpdTrackState state;
  guint age;
  guint missed;
  GstClockTime first_seen;
  GstClockTime last_seen;
  gdouble ego_x;
  gdouble ego_z;
  gdouble ego_vx;
  gdouble ego_vz;
  gdouble world_x;
  gdouble world_z;
  gdouble world_vx;
  gdouble world_vz;
} PpdTrack;

typedef struct _PpdTracksMeta PpdTracksMeta;

/**
 * PpdTracksMeta:
 * @meta: parent #GstMeta
 * @n_tracks: number of tracks
 * @tracks: (array length=n_tracks): the tracks
 *
 * The tracks alive at a frame, attached by ppdtrack to every frame.
 * Tagged video, size and orientation: scaling rescales the boxes.
 */
struct _PpdTracksMeta {
  GstMeta meta;

  guint n_tracks;
  PpdTrack *tracks;

  /*< private >*/
  guint capacity;
};

GType ppd_tracks_meta_api_get_type (void);
const GstMetaInfo *ppd_tracks_meta_get_info (void);

PpdTracksMeta *ppd_buffer_add_tracks_meta (GstBuffer *buffer);
PpdTracksMeta *ppd_buffer_get_tracks_meta (GstBuffer *buffer);

void ppd_track_init (PpdTrack *track);
PpdTrack *ppd_tracks_meta_add_track (PpdTracksMeta *meta, const PpdTrack *track);
guint ppd_tracks_meta_get_n_tracks (const PpdTracksMeta *meta);
PpdTrack *ppd_tracks_meta_get_track (PpdTracksMeta *meta, guint index);
PpdTrack *ppd_tracks_meta_find_track (PpdTracksMeta *meta, guint64 id);
void ppd_buffer_add_tracks_roi_metas (GstBuffer *buffer, const PpdTracksMeta *meta);

G_END_DECLS
