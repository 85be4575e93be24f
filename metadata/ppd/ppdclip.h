/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The `ppd-clip` structure: a clip of events written to a file. ppdeventclips
 * posts it as an element message; ppddiarysink takes it as a custom
 * downstream event and stores the clip with its events. */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define PPD_CLIP_NAME "ppd-clip"

/**
 * PpdClip:
 * @path: the clip's file (borrowed: from the caller, or from the structure read)
 * @start_running_time: running time of the clip's first frame
 * @end_running_time: running time of the end of its last frame
 * @start_stream_time: stream time of the first frame
 * @end_stream_time: stream time of the end of the last frame
 * @frames: frames written
 * @bytes: bytes written
 * @pre_roll_short: the clip starts later than its events' pre-roll asked
 * @post_roll_short: the clip ends before its events' post-roll did
 * @replaces: an earlier clip of the same @path is replaced (its events updated)
 *
 * A clip as a `ppd-clip` structure describes it; its event ids stand in the
 * structure (ppd_clip_structure_get_event_id()).
 */
typedef struct {
  const gchar *path;
  GstClockTime start_running_time;
  GstClockTime end_running_time;
  GstClockTime start_stream_time;
  GstClockTime end_stream_time;
  guint64 frames;
  guint64 bytes;
  gboolean pre_roll_short;
  gboolean post_roll_short;
  gboolean replaces;
} PpdClip;

void ppd_clip_init (PpdClip *clip);
GstStructure *ppd_clip_structure_new (const PpdClip *clip, const guint64 *event_ids,
    guint n_event_ids);
gboolean ppd_clip_from_structure (const GstStructure *structure, PpdClip *clip);
guint ppd_clip_structure_get_n_event_ids (const GstStructure *structure);
guint64 ppd_clip_structure_get_event_id (const GstStructure *structure, guint index);

G_END_DECLS
