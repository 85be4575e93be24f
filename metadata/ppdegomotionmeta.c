/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdegomotionmeta
 * @title: PpdEgoMotionMeta
 * @short_description: ego motion and ground homography of a frame
 */
#include "ppd/ppdegomotionmeta.h"

#include <math.h>
#include <string.h>

GType
ppd_ego_motion_meta_api_get_type (void)
{
  static GType type = 0;
  static const gchar *tags[] = { NULL };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("PpdEgoMotionMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return type;
}

static gboolean
ego_motion_meta_init (GstMeta * meta, gpointer params, GstBuffer * buffer)
{
  PpdEgoMotionMeta *m = (PpdEgoMotionMeta *) meta;
  /* Everything zero except the homography, which starts as identity with no
   * frame size: "no homography known". */
  memset ((guint8 *) m + sizeof (GstMeta), 0,
      sizeof (PpdEgoMotionMeta) - sizeof (GstMeta));
  m->homography[0] = m->homography[4] = m->homography[8] = 1.0;
  return TRUE;
}

static gboolean
ego_motion_meta_transform (GstBuffer * dest, GstMeta * meta, GstBuffer * src,
    GQuark type, gpointer data)
{
  PpdEgoMotionMeta *smeta = (PpdEgoMotionMeta *) meta, *dmeta;

  /* Only copies: the meta has no tags, so no scale or conversion reaches it,
   * and nothing in it depends on the pixels. */
  if (!GST_META_TRANSFORM_IS_COPY (type))
    return FALSE;
  dmeta = ppd_buffer_add_ego_motion_meta (dest);
  if (!dmeta)
    return FALSE;
  memcpy ((guint8 *) dmeta + sizeof (GstMeta),
      (const guint8 *) smeta + sizeof (GstMeta),
      sizeof (PpdEgoMotionMeta) - sizeof (GstMeta));
  return TRUE;
}

/**
 * ppd_ego_motion_meta_get_info:
 *
 * Returns: (transfer none): the #GstMetaInfo of #PpdEgoMotionMeta
 */
const GstMetaInfo *
ppd_ego_motion_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  if (g_once_init_enter ((GstMetaInfo **) & info)) {
    const GstMetaInfo *i = gst_meta_register (PPD_EGO_MOTION_META_API_TYPE,
        "PpdEgoMotionMeta", sizeof (PpdEgoMotionMeta), ego_motion_meta_init,
        NULL, ego_motion_meta_transform);
    g_once_init_leave ((GstMetaInfo **) & info, (GstMetaInfo *) i);
  }
  return info;
}

/**
 * ppd_buffer_add_ego_motion_meta:
 * @buffer: a writable #GstBuffer
 *
 * Adds an ego-motion meta with every field zero, @valid %FALSE and no homography.
 *
 * Returns: (transfer none): the new meta
 */
PpdEgoMotionMeta *
ppd_buffer_add_ego_motion_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdEgoMotionMeta *) gst_buffer_add_meta (buffer,
      PPD_EGO_MOTION_META_INFO, NULL);
}

/**
 * ppd_buffer_get_ego_motion_meta:
 * @buffer: a #GstBuffer
 *
 * Returns: (transfer none) (nullable): the buffer's ego-motion meta, or %NULL
 */
PpdEgoMotionMeta *
ppd_buffer_get_ego_motion_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdEgoMotionMeta *) gst_buffer_get_meta (buffer,
      PPD_EGO_MOTION_META_API_TYPE);
}

/**
 * ppd_ego_motion_meta_set_homography:
 * @meta: a #PpdEgoMotionMeta
 * @homography: (array fixed-size=9): image->ground homography, row-major
 * @width: width of the frames it maps, pixels
 * @height: height of the frames it maps, pixels
 */
void
ppd_ego_motion_meta_set_homography (PpdEgoMotionMeta * meta,
    const gdouble * homography, guint width, guint height)
{
  g_return_if_fail (meta != NULL && homography != NULL);
  memcpy (meta->homography, homography, sizeof (meta->homography));
  meta->homography_width = width;
  meta->homography_height = height;
}

/**
 * ppd_ego_motion_meta_get_homography:
 * @meta: a #PpdEgoMotionMeta
 *
 * Returns: (transfer none) (array fixed-size=9) (nullable): the image->ground
 *   homography, row-major, or %NULL when the meta carries none
 */
const gdouble *
ppd_ego_motion_meta_get_homography (const PpdEgoMotionMeta * meta)
{
  g_return_val_if_fail (meta != NULL, NULL);
  if (meta->homography_width == 0 || meta->homography_height == 0)
    return NULL;
  return meta->homography;
}

/**
 * ppd_ego_motion_meta_image_to_ground:
 * @meta: a #PpdEgoMotionMeta
 * @u: pixel column in a frame of @frame_width x @frame_height
 * @v: pixel row
 * @frame_width: width of the frame @u and @v refer to (it may have been scaled
 *   since the homography was computed)
 * @frame_height: height of that frame
 * @ground_x: (out): lateral ground position, metres, ego frame
 * @ground_z: (out): forward ground position, metres, ego frame
 *
 * Maps a pixel where something touches the road to its place on the road.
 *
 * Returns: %FALSE when there is no homography or the pixel is at or above the horizon
 */
gboolean
ppd_ego_motion_meta_image_to_ground (const PpdEgoMotionMeta * meta,
    gdouble u, gdouble v, guint frame_width, guint frame_height,
    gdouble * ground_x, gdouble * ground_z)
{
  const gdouble *h;
  gdouble su, sv, w;

  g_return_val_if_fail (meta != NULL, FALSE);
  if (meta->homography_width == 0 || meta->homography_height == 0 ||
      frame_width == 0 || frame_height == 0)
    return FALSE;
  su = u * meta->homography_width / frame_width;
  sv = v * meta->homography_height / frame_height;
  h = meta->homography;
  w = h[6] * su + h[7] * sv + h[8];
  /* w is 1 / depth for points on the road ahead, <= 0 beyond the horizon. The
   * sign convention is the producer's: ppdodometry normalises it. */
  if (!(w > 1e-12))
    return FALSE;
  if (ground_x)
    *ground_x = (h[0] * su + h[1] * sv + h[2]) / w;
  if (ground_z)
    *ground_z = (h[3] * su + h[4] * sv + h[5]) / w;
  return TRUE;
}
