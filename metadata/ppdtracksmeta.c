/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdtracksmeta
 * @title: PpdTracksMeta
 * @short_description: the tracks alive at a frame
 */
#include "ppd/ppdtracksmeta.h"
#include "ppdmetaprivate.h"

#include <stddef.h>
#include <string.h>

static const PpdRecordLayout tracks_layout = {
  sizeof (PpdTrack), offsetof (PpdTrack, x)
};

GType
ppd_tracks_meta_api_get_type (void)
{
  static GType type = 0;
  static const gchar *tags[] = { GST_META_TAG_VIDEO_STR,
    GST_META_TAG_VIDEO_SIZE_STR, GST_META_TAG_VIDEO_ORIENTATION_STR, NULL
  };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("PpdTracksMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return type;
}

static gboolean
tracks_meta_transform (GstBuffer * dest, GstMeta * meta, GstBuffer * src,
    GQuark type, gpointer data)
{
  return ppd_record_array_meta_transform (dest, meta, src, type, data,
      PPD_TRACKS_META_INFO, &tracks_layout);
}

/**
 * ppd_tracks_meta_get_info:
 *
 * Returns: (transfer none): the #GstMetaInfo of #PpdTracksMeta
 */
const GstMetaInfo *
ppd_tracks_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  G_STATIC_ASSERT (offsetof (PpdTracksMeta, n_tracks) ==
      offsetof (PpdRecordArrayMeta, n_items));
  G_STATIC_ASSERT (offsetof (PpdTracksMeta, tracks) ==
      offsetof (PpdRecordArrayMeta, items));
  G_STATIC_ASSERT (offsetof (PpdTracksMeta, capacity) ==
      offsetof (PpdRecordArrayMeta, capacity));

  if (g_once_init_enter ((GstMetaInfo **) & info)) {
    const GstMetaInfo *i = gst_meta_register (PPD_TRACKS_META_API_TYPE,
        "PpdTracksMeta", sizeof (PpdTracksMeta), ppd_record_array_meta_init,
        ppd_record_array_meta_free, tracks_meta_transform);
    g_once_init_leave ((GstMetaInfo **) & info, (GstMetaInfo *) i);
  }
  return info;
}

/**
 * ppd_buffer_add_tracks_meta:
 * @buffer: a writable #GstBuffer
 *
 * Adds an empty tracks meta.
 *
 * Returns: (transfer none): the new meta
 */
PpdTracksMeta *
ppd_buffer_add_tracks_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdTracksMeta *) gst_buffer_add_meta (buffer, PPD_TRACKS_META_INFO,
      NULL);
}

/**
 * ppd_buffer_get_tracks_meta:
 * @buffer: a #GstBuffer
 *
 * Returns: (transfer none) (nullable): the buffer's tracks meta, or %NULL
 */
PpdTracksMeta *
ppd_buffer_get_tracks_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdTracksMeta *) gst_buffer_get_meta (buffer,
      PPD_TRACKS_META_API_TYPE);
}

/**
 * ppd_track_init:
 * @track: the record to reset
 *
 * Sets every field to zero and the times to %GST_CLOCK_TIME_NONE.
 */
void
ppd_track_init (PpdTrack * track)
{
  g_return_if_fail (track != NULL);
  memset (track, 0, sizeof (*track));
  track->first_seen = track->last_seen = GST_CLOCK_TIME_NONE;
}

/**
 * ppd_tracks_meta_add_track:
 * @meta: a #PpdTracksMeta
 * @track: the track to copy in
 *
 * Returns: (transfer none): the stored copy, valid until the next addition
 */
PpdTrack *
ppd_tracks_meta_add_track (PpdTracksMeta * meta, const PpdTrack * track)
{
  g_return_val_if_fail (meta != NULL && track != NULL, NULL);
  return ppd_record_array_meta_append ((GstMeta *) meta, &tracks_layout, track);
}

/**
 * ppd_tracks_meta_get_n_tracks:
 * @meta: a #PpdTracksMeta
 *
 * Returns: the number of tracks
 */
guint
ppd_tracks_meta_get_n_tracks (const PpdTracksMeta * meta)
{
  g_return_val_if_fail (meta != NULL, 0);
  return meta->n_tracks;
}

/**
 * ppd_tracks_meta_get_track:
 * @meta: a #PpdTracksMeta
 * @index: from 0 to n_tracks - 1
 *
 * Returns: (transfer none) (nullable): the track, or %NULL past the end
 */
PpdTrack *
ppd_tracks_meta_get_track (PpdTracksMeta * meta, guint index)
{
  g_return_val_if_fail (meta != NULL, NULL);
  return index < meta->n_tracks ? &meta->tracks[index] : NULL;
}

/**
 * ppd_tracks_meta_find_track:
 * @meta: a #PpdTracksMeta
 * @id: a track id
 *
 * Returns: (transfer none) (nullable): the track with that id, or %NULL
 */
PpdTrack *
ppd_tracks_meta_find_track (PpdTracksMeta * meta, guint64 id)
{
  guint i;

  g_return_val_if_fail (meta != NULL, NULL);
  for (i = 0; i < meta->n_tracks; i++)
    if (meta->tracks[i].id == id)
      return &meta->tracks[i];
  return NULL;
}

/**
 * ppd_buffer_add_tracks_roi_metas:
 * @buffer: a writable #GstBuffer
 * @meta: the tracks meta of @buffer
 *
 * Adds a #GstVideoRegionOfInterestMeta for every track in the picture (not
 * those with an empty box), with a "tracking" param holding its id, so that
 * stock elements and tools see the boxes.
 */
void
ppd_buffer_add_tracks_roi_metas (GstBuffer * buffer, const PpdTracksMeta * meta)
{
  guint i;

  g_return_if_fail (GST_IS_BUFFER (buffer) && meta != NULL);
  for (i = 0; i < meta->n_tracks; i++) {
    const PpdTrack *t = &meta->tracks[i];
    if (t->w <= 0 || t->h <= 0)
      continue;
    ppd_add_roi_meta (buffer, t->object_class, t->vehicle_type, (gint) i,
        t->x, t->y, t->w, t->h, t->score, TRUE, t->id);
  }
}
