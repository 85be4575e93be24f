/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The `ppd-gap` custom downstream event: the video stopped (a camera that
 * went away, a lost connection) and starts again with the next buffer.
 * ppdsrc sends it before the first buffer after a reconnection, and posts
 * the same structure as an element message. Fields:
 *   lost     (guint64) running time of the last buffer before the gap
 *   resumed  (guint64) running time of the first buffer after it
 *   reason   (string)  why the source was rebuilt, or PPD_GAP_REASON_SCENE_CUT
 * ppdodometry, ppdtrack and ppdevents start their measurements again
 * instead of spanning the gap; ppddiarysink records it. ppdodometry sends
 * one at a scene cut (the picture jumped to another shot), where ppdevents
 * also ends every event: the drive does not go on across a cut. */
#pragma once

#include <gst/gst.h>

#define PPD_GAP_EVENT_NAME "ppd-gap"
#define PPD_GAP_REASON_SCENE_CUT "scene cut"

static inline GstStructure *
ppd_gap_structure_new (GstClockTime lost, GstClockTime resumed, const gchar * reason)
{
  return gst_structure_new (PPD_GAP_EVENT_NAME, "lost", G_TYPE_UINT64, (guint64) lost,
      "resumed", G_TYPE_UINT64, (guint64) resumed, "reason", G_TYPE_STRING,
      reason ? reason : "", NULL);
}

/* TRUE when `event` is a ppd-gap event; its times (GST_CLOCK_TIME_NONE when
 * absent) into `lost` and `resumed` when not NULL. */
static inline gboolean
ppd_gap_event_parse (GstEvent * event, GstClockTime * lost, GstClockTime * resumed)
{
  if (GST_EVENT_TYPE (event) != GST_EVENT_CUSTOM_DOWNSTREAM)
    return FALSE;
  const GstStructure *s = gst_event_get_structure (event);
  if (!s || !gst_structure_has_name (s, PPD_GAP_EVENT_NAME))
    return FALSE;
  guint64 v;
  if (lost)
    *lost = gst_structure_get_uint64 (s, "lost", &v) ? v : GST_CLOCK_TIME_NONE;
  if (resumed)
    *resumed = gst_structure_get_uint64 (s, "resumed", &v) ? v : GST_CLOCK_TIME_NONE;
  return TRUE;
}
