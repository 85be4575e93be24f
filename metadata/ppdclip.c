/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdclip
 * @title: ppd-clip
 * @short_description: the structure of a clip of events
 */
#include "ppd/ppdclip.h"

#include <string.h>

/**
 * ppd_clip_init:
 * @clip: the record to reset
 *
 * Sets every field to zero, the path to %NULL and the times to
 * %GST_CLOCK_TIME_NONE.
 */
void
ppd_clip_init (PpdClip * clip)
{
  g_return_if_fail (clip != NULL);
  memset (clip, 0, sizeof (*clip));
  clip->start_running_time = clip->end_running_time = GST_CLOCK_TIME_NONE;
  clip->start_stream_time = clip->end_stream_time = GST_CLOCK_TIME_NONE;
}

/**
 * ppd_clip_structure_new:
 * @clip: the clip
 * @event_ids: (array length=n_event_ids): the events it shows
 * @n_event_ids: how many
 *
 * Returns: (transfer full): a `ppd-clip` structure with the fields `path`
 *   (string), `start`, `end` (guint64 running time), `stream-start`,
 *   `stream-end` (guint64 stream time), `duration`, `frames`, `bytes`
 *   (guint64), `pre-roll-short`, `post-roll-short`, `replaces` (gboolean) and
 *   `event-ids` (a GstValueArray of guint64)
 */
GstStructure *
ppd_clip_structure_new (const PpdClip * clip, const guint64 * event_ids, guint n_event_ids)
{
  GValue ids = G_VALUE_INIT;
  GstStructure *s;
  guint i;

  g_return_val_if_fail (clip != NULL, NULL);
  gst_value_array_init (&ids, n_event_ids);
  for (i = 0; i < n_event_ids; i++) {
    GValue v = G_VALUE_INIT;
    g_value_init (&v, G_TYPE_UINT64);
    g_value_set_uint64 (&v, event_ids[i]);
    gst_value_array_append_and_take_value (&ids, &v);
  }
  s = gst_structure_new (PPD_CLIP_NAME,
      "path", G_TYPE_STRING, clip->path,
      "start", G_TYPE_UINT64, clip->start_running_time,
      "end", G_TYPE_UINT64, clip->end_running_time,
      "stream-start", G_TYPE_UINT64, clip->start_stream_time,
      "stream-end", G_TYPE_UINT64, clip->end_stream_time,
      "duration", G_TYPE_UINT64, clip->end_running_time - clip->start_running_time,
      "frames", G_TYPE_UINT64, clip->frames,
      "bytes", G_TYPE_UINT64, clip->bytes,
      "pre-roll-short", G_TYPE_BOOLEAN, clip->pre_roll_short,
      "post-roll-short", G_TYPE_BOOLEAN, clip->post_roll_short,
      "replaces", G_TYPE_BOOLEAN, clip->replaces, NULL);
  gst_structure_take_value (s, "event-ids", &ids);
  return s;
}

/**
 * ppd_clip_from_structure:
 * @structure: a structure, of a message or an event
 * @clip: (out caller-allocates): the clip it describes; @path points into
 *   @structure
 *
 * Reads the fields ppd_clip_structure_new() writes; a missing one keeps
 * ppd_clip_init()'s value. `location` is read for a missing `path` (the
 * form ppddiarysink documented first).
 *
 * Returns: %FALSE when @structure is no `ppd-clip`
 */
gboolean
ppd_clip_from_structure (const GstStructure * structure, PpdClip * clip)
{
  g_return_val_if_fail (clip != NULL, FALSE);
  ppd_clip_init (clip);
  if (!structure || !gst_structure_has_name (structure, PPD_CLIP_NAME))
    return FALSE;
  clip->path = gst_structure_get_string (structure, "path");
  if (!clip->path)
    clip->path = gst_structure_get_string (structure, "location");
  gst_structure_get_uint64 (structure, "start", &clip->start_running_time);
  gst_structure_get_uint64 (structure, "end", &clip->end_running_time);
  gst_structure_get_uint64 (structure, "stream-start", &clip->start_stream_time);
  gst_structure_get_uint64 (structure, "stream-end", &clip->end_stream_time);
  gst_structure_get_uint64 (structure, "frames", &clip->frames);
  gst_structure_get_uint64 (structure, "bytes", &clip->bytes);
  gst_structure_get_boolean (structure, "pre-roll-short", &clip->pre_roll_short);
  gst_structure_get_boolean (structure, "post-roll-short", &clip->post_roll_short);
  gst_structure_get_boolean (structure, "replaces", &clip->replaces);
  return TRUE;
}

/**
 * ppd_clip_structure_get_n_event_ids:
 * @structure: a `ppd-clip` structure
 *
 * Returns: how many events the clip shows: the length of `event-ids`, or 1
 *   for a structure with a single `event-id` instead
 */
guint
ppd_clip_structure_get_n_event_ids (const GstStructure * structure)
{
  const GValue *ids = gst_structure_get_value (structure, "event-ids");
  if (ids && GST_VALUE_HOLDS_ARRAY (ids))
    return gst_value_array_get_size (ids);
  return gst_structure_has_field_typed (structure, "event-id", G_TYPE_UINT64) ? 1 : 0;
}

/**
 * ppd_clip_structure_get_event_id:
 * @structure: a `ppd-clip` structure
 * @index: from 0 to ppd_clip_structure_get_n_event_ids() - 1
 *
 * Returns: that event's id, or 0 past the end
 */
guint64
ppd_clip_structure_get_event_id (const GstStructure * structure, guint index)
{
  const GValue *ids = gst_structure_get_value (structure, "event-ids");
  guint64 id = 0;
  if (ids && GST_VALUE_HOLDS_ARRAY (ids)) {
    const GValue *v = index < gst_value_array_get_size (ids) ?
        gst_value_array_get_value (ids, index) : NULL;
    return v && G_VALUE_HOLDS_UINT64 (v) ? g_value_get_uint64 (v) : 0;
  }
  if (index == 0)
    gst_structure_get_uint64 (structure, "event-id", &id);
  return id;
}
