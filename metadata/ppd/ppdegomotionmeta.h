/* PpdEgoMotionMeta: where the camera car is and how it moves.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define PPD_EGO_MOTION_META_API_TYPE (ppd_ego_motion_meta_api_get_type ())
#define PPD_EGO_MOTION_META_INFO (ppd_ego_motion_meta_get_info ())

typedef struct _PpdEgoMotionMeta PpdEgoMotionMeta;

/**
 * PpdEgoMotionMeta:
 * @meta: parent #GstMeta
 * @valid: whether the motion of this frame was measured; when %FALSE the pose
 *   and rates are a prediction from earlier frames (or zero at the start)
 * @x: lateral position relative to the drive start, metres (right positive)
 * @y: vertical position relative to the drive start, metres (down positive:
 *   a climb reads negative)
 * @z: forward position relative to the drive start, metres
 * @yaw: heading relative to the drive start, radians (positive turns right)
 * @pitch: camera pitch relative to the drive start, radians (positive down)
 * @roll: camera roll relative to the drive start, radians (positive clockwise
 *   as seen from behind the camera); with @yaw and @pitch the camera's
 *   attitude R = Ry(@yaw) Rx(-@pitch) Rz(@roll)
 * @speed: forward speed, m/s
 * @accel_long: longitudinal acceleration, m/s² (negative when braking)
 * @accel_lat: lateral acceleration, m/s² (positive to the right)
 * @yaw_rate: rad/s (positive turning right)
 * @inliers: feature matches consistent with the motion estimate
 * @quality: 0 (no estimate) to 1 (fully trusted)
 * @homography: image->ground homography, row-major 3x3: a pixel (u, v) of a
 *   frame of @homography_width x @homography_height maps to the ego-frame ground
 *   point (X lateral, Z forward) in metres
 * @homography_width: frame width the homography refers to, 0 when there is none
 * @homography_height: frame height the homography refers to, 0 when there is none
 *
 * Ego motion of a frame, attached by ppdodometry. It has no tags: nothing in it
 * changes when the frame is converted or scaled, since the homography carries
 * the frame size it refers to (see ppd_ego_motion_meta_image_to_ground()).
 */
struct _PpdEgoMotionMeta {
  GstMeta meta;

  gboolean valid;
  gdouble x;
  gdouble y;
  gdouble z;
  gdouble yaw;
  gdouble pitch;
  gdouble roll;
  gdouble speed;
  gdouble accel_long;
  gdouble accel_lat;
  gdouble yaw_rate;
  guint inliers;
  gdouble quality;
  gdouble homography[9];
  guint homography_width;
  guint homography_height;
};

GType ppd_ego_motion_meta_api_get_type (void);
const GstMetaInfo *ppd_ego_motion_meta_get_info (void);

PpdEgoMotionMeta *ppd_buffer_add_ego_motion_meta (GstBuffer *buffer);
PpdEgoMotionMeta *ppd_buffer_get_ego_motion_meta (GstBuffer *buffer);

void ppd_ego_motion_meta_set_homography (PpdEgoMotionMeta *meta,
    const gdouble *homography, guint width, guint height);
const gdouble *ppd_ego_motion_meta_get_homography (const PpdEgoMotionMeta *meta);
gboolean ppd_ego_motion_meta_image_to_ground (const PpdEgoMotionMeta *meta,
    gdouble u, gdouble v, guint frame_width, guint frame_height,
    gdouble *ground_x, gdouble *ground_z);

G_END_DECLS
