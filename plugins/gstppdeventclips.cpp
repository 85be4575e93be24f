/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdeventclips
 * @title: ppdeventclips
 *
 * A sink that writes a browser-playable WebM (VP8) clip of every driving
 * event it sees in the #PpdEventMeta of its buffers, from `pre-roll` seconds
 * before the event's start to `post-roll` seconds after its end, from any raw
 * video source (file, RTSP, camera). Put it on a branch of a tee after
 * ppdevents.
 *
 * Every frame is encoded once (VP8, realtime, a keyframe forced every
 * `keyframe-interval` seconds) into a ring of encoded frames in memory that
 * spans `ring-duration` seconds and at most `ring-max-bytes`: memory stays
 * bounded whatever the drive's length. When an event is reported (ppdevents
 * reports it up to 2 s after its end, with its start further back), the ring
 * is written into a new file from the last keyframe at or before the start
 * of the pre-roll, without re-encoding, and the following frames are added
 * as they come until the post-roll is over. Events whose clips would overlap
 * (less than pre-roll + post-roll apart) share one clip, even when the second
 * is reported after the first clip was finished (see `replaces`). An update of an
 * event (same id, not yet complete) lengthens its clip.
 *
 * For each clip written the element posts an element message named
 * `ppd-clip`, before EOS for clips that EOS finishes:
 *
 * - `path` (string): the file, `folder/<file-prefix>event-<first id>.webm`
 * - `event-ids` (GstValueArray of guint64): the events it shows
 * - `start`, `end` (guint64, GstClockTime): running time of the clip's first
 *   frame and of the end of its last frame
 * - `stream-start`, `stream-end` (guint64, GstClockTime): the same in stream
 *   time (position in a file source)
 * - `duration` (guint64, GstClockTime): `end` - `start`; the file's
 *   timestamps start at 0
 * - `frames`, `bytes` (guint64)
 * - `pre-roll-short` (gboolean): the clip starts after the first event's start
 *   minus the pre-roll (the stream began later, or the event is older than
 *   the ring)
 * - `post-roll-short` (gboolean): EOS (or a flush or format change) came
 *   before the post-roll was over; the file is finished and playable
 * - `replaces` (gboolean): this clip rewrote the one an earlier `ppd-clip`
 *   message gave at the same `path`, because an event reported after that
 *   clip was finished overlaps it (a long event, recognised late); its
 *   `event-ids` are the earlier ones and the new. Possible while the ring
 *   still holds all of the earlier clip's video; later, the event gets a
 *   clip of its own.
 *
 * Files are written as `PATH.part` and renamed to `PATH` when finished, so
 * `PATH` is always a whole clip.
 *
 * A clip that cannot be written (folder not writable, disk full) is a
 * warning on the bus naming its events; the video keeps flowing. Events
 * that a custom downstream event named `ppd-event` (fields `id`, `start`,
 * `end` as running times, optional `complete`) announces are taken too.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! ppdodometry !
 *     ppddetect ! ppdtrack ! ppdevents ! tee name=t t. ! queue ! ppdmetadump location=m.jsonl !
 *     fakesink t. ! queue ! ppdeventclips folder=clips pre-roll=5 post-roll=5
 * ]| writes a clip of every event recognised in the drive to clips/.
 */
#include "gstppdeventclips.h"

#include "ppdcliprecorder.h"
#include "ppdelement.h"
#include "ppdproperties.h"

#include <ppd/ppdmeta.h>

#include <ctime>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_event_clips_debug);
#define GST_CAT_DEFAULT gst_ppd_event_clips_debug

#define DEFAULT_FOLDER "clips"
#define DEFAULT_PRE_ROLL 5.0
#define DEFAULT_POST_ROLL 5.0
#define DEFAULT_KEYFRAME_INTERVAL 1.0
#define DEFAULT_BITRATE 1000
#define DEFAULT_MAX_WIDTH 640
#define DEFAULT_RING_DURATION 70.0
#define DEFAULT_RING_MAX_BYTES (32 * 1024 * 1024)

enum {
  PROP_0,
  PROP_FOLDER,
  PROP_FILE_PREFIX,
  PROP_PRE_ROLL,
  PROP_POST_ROLL,
  PROP_KEYFRAME_INTERVAL,
  PROP_BITRATE,
  PROP_MAX_WIDTH,
  PROP_RING_DURATION,
  PROP_RING_MAX_BYTES,
  PROP_STATS,
};

struct _GstPpdEventClips {
  GstBin parent;

  GstPad *sinkpad;              /* ghost pad onto the recorder's bin */

  /* properties, under the object lock: the recorder's settings, but its
   * folder, file prefix and bitrate (here in kbit/s), held as such */
  gchar *folder;
  gchar *file_prefix;
  guint bitrate;
  PpdClipRecorderSettings settings;

  /* from READY to NULL; created and freed in change_state only */
  PpdClipRecorder *recorder;
};

G_DEFINE_TYPE (GstPpdEventClips, gst_ppd_event_clips, GST_TYPE_BIN);
GST_ELEMENT_REGISTER_DEFINE (ppdeventclips, "ppdeventclips", GST_RANK_NONE,
    GST_TYPE_PPD_EVENT_CLIPS);

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw"));


/* The recorder has its own lock; it only changes with the state. */
static void
read_stats (GObject * object, GValue * value)
{
  GstPpdEventClips *self = GST_PPD_EVENT_CLIPS (object);
  PpdClipRecorderStats st = { };
  if (self->recorder)
    ppd_clip_recorder_get_stats (self->recorder, &st);
  g_value_take_boxed (value, gst_structure_new ("ppd-clip-stats",
      "ring-frames", G_TYPE_UINT64, st.ring_frames,
      "ring-bytes", G_TYPE_UINT64, st.ring_bytes,
      "ring-span", G_TYPE_UINT64, st.ring_span,
      "frames-encoded", G_TYPE_UINT64, st.frames_encoded,
      "clips-written", G_TYPE_UINT64, st.clips_written,
      "clips-failed", G_TYPE_UINT64, st.clips_failed,
      "open-clips", G_TYPE_UINT, st.open_clips,
      "pending-clips", G_TYPE_UINT, st.pending_clips, NULL));
}

#define CLIPS(member) PPD_MEMBER (GstPpdEventClips, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_FOLDER, "folder", "Folder",
      "Folder the clips are written to, created if missing", CLIPS (folder), DEFAULT_FOLDER),
  ppd_property_string (PROP_FILE_PREFIX, "file-prefix", "File prefix",
      "Start of each clip's file name, before \"event-<id>.webm\" (default: "
      "\"drive-<local start time YYYYmmdd-HHMMSS>-\")", CLIPS (file_prefix), NULL),
  ppd_property_number (PROP_PRE_ROLL, "pre-roll", "Pre-roll",
      "Seconds of video before the event's start",
      CLIPS (settings.pre_roll), 0, 60, DEFAULT_PRE_ROLL),
  ppd_property_number (PROP_POST_ROLL, "post-roll", "Post-roll",
      "Seconds of video after the event's end",
      CLIPS (settings.post_roll), 0, 60, DEFAULT_POST_ROLL),
  ppd_property_number (PROP_KEYFRAME_INTERVAL, "keyframe-interval", "Keyframe interval",
      "Seconds between forced keyframes; a clip may start up to this much "
      "before its pre-roll",
      CLIPS (settings.keyframe_interval), 0.1, 10, DEFAULT_KEYFRAME_INTERVAL),
  ppd_property_number (PROP_BITRATE, "bitrate", "Bitrate",
      "VP8 target bitrate, kbit/s", CLIPS (bitrate), 16, 100000, DEFAULT_BITRATE),
  ppd_property_number (PROP_MAX_WIDTH, "max-width", "Maximum width",
      "Wider frames are scaled down to this width, aspect kept (0: never)",
      CLIPS (settings.max_width), 0, 8192, DEFAULT_MAX_WIDTH),
  ppd_property_number (PROP_RING_DURATION, "ring-duration", "Ring duration",
      "Seconds of encoded video kept in memory to look back from an event "
      "(at least pre-roll + keyframe-interval): must cover the pre-roll plus "
      "how long after its start an event is reported",
      CLIPS (settings.ring_duration), 1, 3600, DEFAULT_RING_DURATION),
  ppd_property_number (PROP_RING_MAX_BYTES, "ring-max-bytes", "Ring maximum bytes",
      "Bound of the encoded bytes kept in memory, whatever ring-duration says",
      CLIPS (settings.ring_max_bytes), 1024 * 1024, G_MAXUINT64, DEFAULT_RING_MAX_BYTES),
  ppd_property_structure (PROP_STATS, "stats", "Statistics",
      "ring-frames, ring-bytes, ring-span (ns), frames-encoded, clips-written, "
      "clips-failed, open-clips, pending-clips", read_stats),
};

/* Called by the recorder, from the streaming thread or the one changing state. */
static void
clip_done (const PpdClipInfo * clip, gpointer user_data)
{
  GstPpdEventClips *self = GST_PPD_EVENT_CLIPS (user_data);
  GString *ids = g_string_new (NULL);
  for (guint i = 0; i < clip->n_events; i++)
    g_string_append_printf (ids, "%s%" G_GUINT64_FORMAT, i ? ", " : "", clip->event_ids[i]);

  if (clip->error) {
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
        ("Could not write the clip of events %s.", ids->str),
        ("%s: %s", clip->clip.path ? clip->clip.path : "(no file)", clip->error->message));
    g_string_free (ids, TRUE);
    return;
  }
  const PpdClip & c = clip->clip;
  const GstClockTime duration = c.end_running_time - c.start_running_time;
  GstStructure *s = ppd_clip_structure_new (&c, clip->event_ids, clip->n_events);
  GST_INFO_OBJECT (self, "clip %s of events %s: %.2f s from %" GST_TIME_FORMAT,
      c.path, ids->str, (double) duration / GST_SECOND, GST_TIME_ARGS (c.start_stream_time));
  g_string_free (ids, TRUE);
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
}

/* Reads the events off the buffers (and custom events) going into the bin. */
static GstPadProbeReturn
watch_events (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  GstPpdEventClips *self = GST_PPD_EVENT_CLIPS (user_data);
  if (!self->recorder)
    return GST_PAD_PROBE_OK;
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    PpdEventMeta *meta = ppd_buffer_get_event_meta (GST_PAD_PROBE_INFO_BUFFER (info));
    for (guint i = 0; meta && i < meta->n_events; i++) {
      const PpdEvent & e = meta->events[i];
      ppd_clip_recorder_request (self->recorder, e.id, e.start_running_time,
          e.end_running_time, e.complete);
    }
    return GST_PAD_PROBE_OK;
  }
  GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
  const GstStructure *s = gst_event_get_structure (ev);
  PpdEvent e;
  if (GST_EVENT_TYPE (ev) == GST_EVENT_CUSTOM_DOWNSTREAM && s && ppd_event_from_structure (s, &e))
    ppd_clip_recorder_request (self->recorder, e.id, e.start_running_time, e.end_running_time,
        e.complete);
  return GST_PAD_PROBE_OK;
}

static gboolean
start_recorder (GstPpdEventClips * self)
{
  GST_OBJECT_LOCK (self);
  PpdClipRecorderSettings s = self->settings;
  gchar *folder = g_strdup (self->folder && *self->folder ? self->folder : ".");
  gchar *prefix = g_strdup (self->file_prefix);
  s.bitrate = self->bitrate * 1000;
  GST_OBJECT_UNLOCK (self);

  if (!prefix) {
    /* Clips of many drives may share a folder: name them after the drive's
     * start unless told otherwise. */
    prefix = ppd_clip_recorder_drive_prefix ();
  }
  s.folder = folder;
  s.file_prefix = prefix;
  ppd_clip_recorder_check_folder (GST_ELEMENT (self), folder);
  self->recorder = ppd_clip_recorder_new (&s, clip_done, self);
  g_free (folder);
  g_free (prefix);
  if (!self->recorder) {
    GST_ELEMENT_ERROR (self, CORE, MISSING_PLUGIN,
        ("The clip recorder needs " PPD_CLIP_RECORDER_NEEDS "."), (NULL));
    return FALSE;
  }
  GstElement *bin = ppd_clip_recorder_get_bin (self->recorder);
  gst_bin_add (GST_BIN (self), bin);
  GstPad *target = gst_element_get_static_pad (bin, "sink");
  gst_ghost_pad_set_target (GST_GHOST_PAD (self->sinkpad), target);
  gst_object_unref (target);
  return TRUE;
}

static void
stop_recorder (GstPpdEventClips * self)
{
  if (!self->recorder)
    return;
  gst_ghost_pad_set_target (GST_GHOST_PAD (self->sinkpad), NULL);
  GstElement *bin = ppd_clip_recorder_get_bin (self->recorder);
  gst_element_set_state (bin, GST_STATE_NULL);
  gst_bin_remove (GST_BIN (self), bin);
  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SINK);   /* removing the bin cleared it */
  ppd_clip_recorder_free (self->recorder);
  self->recorder = NULL;
}

static GstStateChangeReturn
gst_ppd_event_clips_change_state (GstElement * element, GstStateChange transition)
{
  GstPpdEventClips *self = GST_PPD_EVENT_CLIPS (element);

  if (transition == GST_STATE_CHANGE_NULL_TO_READY && !start_recorder (self))
    return GST_STATE_CHANGE_FAILURE;
  GstStateChangeReturn ret =
      GST_ELEMENT_CLASS (gst_ppd_event_clips_parent_class)->change_state (element, transition);
  if (ret == GST_STATE_CHANGE_FAILURE) {
    if (transition == GST_STATE_CHANGE_NULL_TO_READY)
      stop_recorder (self);
    return ret;
  }
  switch (transition) {
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      /* Stopped without EOS: finish the clips being written so that they play. */
      if (self->recorder)
        ppd_clip_recorder_finish (self->recorder);
      break;
    case GST_STATE_CHANGE_READY_TO_NULL:
      stop_recorder (self);
      break;
    default:
      break;
  }
  return ret;
}

static void
gst_ppd_event_clips_class_init (GstPpdEventClipsClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);

  ppd_element_class_describe (element_class, "ppd event clips", "Sink/Video",
      "Writes a WebM clip with pre- and post-roll of every event in PpdEventMeta",
      &sink_template, NULL);
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_ppd_event_clips_change_state);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_event_clips_debug, "ppdeventclips", 0,
      "ppd event clips");
}

static void
gst_ppd_event_clips_init (GstPpdEventClips * self)
{
  ppd_properties_init (self);

  GstPadTemplate *templ = gst_static_pad_template_get (&sink_template);
  self->sinkpad = gst_ghost_pad_new_no_target_from_template ("sink", templ);
  gst_object_unref (templ);
  gst_pad_add_probe (self->sinkpad, (GstPadProbeType) (GST_PAD_PROBE_TYPE_BUFFER |
          GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM), watch_events, self, NULL);
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);
  /* A sink: the pipeline's EOS waits for the clips inside. */
  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SINK);
}
