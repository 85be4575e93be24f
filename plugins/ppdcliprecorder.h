/* PpdClipRecorder: event clips with pre- and post-roll from a live video
 * stream, in bounded memory.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 *
 * The recorder owns a bin with one "sink" pad taking raw video. The bin
 * encodes every frame to VP8 (keyframes forced every keyframe_interval
 * seconds of running time) into a ring of encoded frames that always starts
 * at a keyframe and spans ring_duration seconds (and at most ring_max_bytes).
 * A request for an event's interval becomes a clip covering
 * [start - pre_roll, end + post_roll]: once the stream reaches the clip's
 * start, the ring is written from the last keyframe at or before it into a
 * WebM file (no re-encoding), then the following frames as they come, until
 * the first frame after the clip's end. Requests whose clips overlap share
 * one clip; one that comes after an overlapping clip was finished rewrites
 * that clip with both while the ring still holds all of its video. EOS on the bin finishes every clip with what there is before the
 * bin posts EOS.
 *
 * Threads: requests come from any thread; frames are handled, and clips
 * written and reported, in the bin's encoder thread (a queue inside the bin
 * gives it its own), or in the thread calling ppd_clip_recorder_finish().
 */
#pragma once

#include <gst/gst.h>

#include <ppd/ppdclip.h>

G_BEGIN_DECLS

typedef struct _PpdClipRecorder PpdClipRecorder;

/**
 * PpdClipRecorderSettings:
 * @folder: where clip files are written (created if missing)
 * @file_prefix: start of every clip's file name, e.g. "drive-20240101-120000-"
 * @pre_roll: seconds of video before an event's start, 0-60
 * @post_roll: seconds of video after an event's end, 0-60
 * @keyframe_interval: seconds between forced keyframes (the pre-roll may
 *   grow by up to this much, never shrink)
 * @bitrate: target VP8 bitrate, bits per second
 * @max_width: frames wider than this are scaled down (aspect kept); 0: never
 * @ring_duration: seconds of encoded video kept to look back from a request:
 *   must cover the pre-roll plus how long after its start an event is reported
 * @ring_max_bytes: hard bound of the ring's encoded bytes
 */
typedef struct {
  const gchar *folder;
  const gchar *file_prefix;
  gdouble pre_roll;
  gdouble post_roll;
  gdouble keyframe_interval;
  guint bitrate;
  guint max_width;
  gdouble ring_duration;
  guint64 ring_max_bytes;
} PpdClipRecorderSettings;

/**
 * PpdClipInfo:
 * @clip: the clip as its `ppd-clip` structure describes it (<ppd/ppdclip.h>):
 *   its path (set even when @error is; the file is then removed), times,
 *   frames, bytes; `pre_roll_short`: it starts after the earliest event's
 *   start minus the pre-roll (the stream began later, or the event was older
 *   than the ring); `post_roll_short`: it ends before the latest event's end
 *   plus the post-roll (EOS, a flush or a format change came first);
 *   `replaces`: it rewrote the one already reported at its path (an event
 *   reported after that clip was finished overlaps it; @event_ids holds the
 *   earlier clip's events and the new ones)
 * @n_events: how many events the clip shows
 * @event_ids: (array length=n_events): their ids, as requested
 * @error: why the clip could not be written; %NULL when it was
 *
 * A finished clip, as handed to the #PpdClipDoneFunc. Valid during the call only.
 */
typedef struct {
  PpdClip clip;
  guint n_events;
  const guint64 *event_ids;
  const GError *error;
} PpdClipInfo;

/**
 * PpdClipRecorderStats:
 * @ring_frames: encoded frames held now
 * @ring_bytes: their bytes
 * @ring_span: running time from the first to the last frame held
 * @frames_encoded: frames that came out of the encoder so far
 * @clips_written: clips finished without error
 * @clips_failed: clips that could not be written
 * @open_clips: clips being written now
 * @pending_clips: requested clips whose start the stream has not reached
 */
typedef struct {
  guint64 ring_frames;
  guint64 ring_bytes;
  GstClockTime ring_span;
  guint64 frames_encoded;
  guint64 clips_written;
  guint64 clips_failed;
  guint open_clips;
  guint pending_clips;
} PpdClipRecorderStats;

typedef void (*PpdClipDoneFunc) (const PpdClipInfo * clip, gpointer user_data);

void ppd_clip_recorder_settings_init (PpdClipRecorderSettings * settings);

/* The file prefix of a drive's clips, "drive-YYYYmmdd-HHMMSS-" of now (local
 * time): the clips of many drives may share a folder. Free with g_free(). */
gchar *ppd_clip_recorder_drive_prefix (void);

/* Warns on `element` when `folder` cannot be made or written into: said at
 * start, when the user can still do something before clips are lost. */
void ppd_clip_recorder_check_folder (GstElement * element, const gchar * folder);

/* What ppd_clip_recorder_new() needs, for the message when it fails. */
#define PPD_CLIP_RECORDER_NEEDS "videoconvert, videoscale, vp8enc, appsink, appsrc, webmmux " \
    "and filesink (gst-plugins-base and -good)"

PpdClipRecorder *ppd_clip_recorder_new (const PpdClipRecorderSettings * settings,
    PpdClipDoneFunc done, gpointer user_data);
GstElement *ppd_clip_recorder_get_bin (PpdClipRecorder * recorder);
void ppd_clip_recorder_request (PpdClipRecorder * recorder, guint64 event_id,
    GstClockTime start_running_time, GstClockTime end_running_time,
    gboolean complete);
void ppd_clip_recorder_finish (PpdClipRecorder * recorder);
void ppd_clip_recorder_get_stats (PpdClipRecorder * recorder,
    PpdClipRecorderStats * stats);
void ppd_clip_recorder_free (PpdClipRecorder * recorder);

G_END_DECLS
