/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The `ppd-gap` structure: the video stopped (a camera that went away, a
 * lost connection, a scene cut) and starts again with the next buffer.
 * ppdsrc sends it downstream as a custom event before the first buffer
 * after a reconnection and posts it as an element message; ppdodometry does
 * the same at a scene cut. ppdodometry, ppdtrack and ppdevents start their
 * measurements again instead of spanning the gap; ppddiarysink records it. */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define PPD_GAP_EVENT_NAME "ppd-gap"
/* The reason of a gap at a scene cut (the picture jumped to another shot),
 * where ppdevents also ends every event: the drive does not go on across a cut. */
#define PPD_GAP_REASON_SCENE_CUT "scene cut"

GstStructure *ppd_gap_structure_new (GstClockTime lost, GstClockTime resumed,
    const gchar *reason);
gboolean ppd_gap_from_structure (const GstStructure *structure, GstClockTime *lost,
    GstClockTime *resumed, const gchar **reason);
gboolean ppd_gap_event_parse (GstEvent *event, GstClockTime *lost, GstClockTime *resumed,
    const gchar **reason);

G_END_DECLS
