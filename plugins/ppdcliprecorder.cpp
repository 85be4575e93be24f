/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* PpdClipRecorder: see ppdcliprecorder.h for what it does and its threads. */
#include "ppdcliprecorder.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>

#include <algorithm>
#include <cerrno>
#include <deque>
#include <list>
#include <mutex>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (ppd_clip_recorder_debug);
#define GST_CAT_DEFAULT ppd_clip_recorder_debug

/* Writing a clip's last frames and index takes milliseconds; a file system
 * that takes longer than this is broken, and the video must not wait on it. */
#define CLIP_CLOSE_TIMEOUT (30 * GST_SECOND)
/* Encoded bytes queued towards one clip's muxer before the encoder thread
 * waits: bounds memory when the ring is dumped into a new clip. */
#define CLIP_QUEUE_BYTES (4 * 1024 * 1024)

namespace {

struct EncodedFrame {
  GstBuffer *buffer;            /* owned */
  GstClockTime running;
  GstClockTime stream;
  GstClockTime duration;
  bool keyframe;
  gsize size;
};

struct EventSpan {
  guint64 id;
  GstClockTime start;
  GstClockTime end;
  bool complete;
};

/* A requested clip: pending until the stream reaches its start, then open
 * (being written) until the first frame after its end. */
struct Clip {
  std::vector<EventSpan> events;
  /* What the clip should cover, running time in ns; signed because an event
   * near the stream's start asks for pre-roll before time 0. */
  gint64 want_start = 0;
  gint64 want_end = 0;

  bool open = false;
  GstElement *pipeline = nullptr;
  GstElement *src = nullptr;
  std::string path;             /* set before opening when it rewrites a clip */
  bool replaces = false;
  GstClockTime first_running = GST_CLOCK_TIME_NONE;
  GstClockTime first_stream = GST_CLOCK_TIME_NONE;
  GstClockTime end_running = GST_CLOCK_TIME_NONE;
  GstClockTime end_stream = GST_CLOCK_TIME_NONE;
  guint64 frames = 0;
  guint64 bytes = 0;
  std::string error;            /* the first thing that went wrong */

  bool all_complete () const {
    return std::all_of (events.begin (), events.end (),
        [](const EventSpan & e) { return e.complete; });
  }
};

/* What a done callback gets, copied out so that it runs without the lock. */
struct FinishedClip {
  std::string path;
  std::vector<guint64> event_ids;
  GstClockTime start_running, end_running, start_stream, end_stream;
  guint64 frames, bytes;
  bool pre_roll_short, post_roll_short, replaces;
  std::string error;
};

/* A clip already written whose video is still all in the ring: an event
 * reported late that overlaps it (a long one, recognised after the clip's
 * post-roll was over) rewrites it with both instead of starting another. */
struct WrittenClip {
  std::string path;
  std::vector<EventSpan> events;
  gint64 want_start, want_end;
  GstClockTime first_running;
};

}  // namespace

struct _PpdClipRecorder {
  /* settings, fixed at creation */
  std::string folder;
  std::string file_prefix;
  GstClockTime pre_roll;
  GstClockTime post_roll;
  GstClockTime keyframe_interval;
  GstClockTime ring_duration;
  guint64 ring_max_bytes;
  PpdClipDoneFunc done;
  gpointer user_data;

  GstElement *bin;
  GstElement *size_filter;      /* the encoded size, set from each input format */
  guint max_width;
  GstElement *encoder;
  GstElement *appsink;
  gulong keyframe_probe;
  gulong flush_probe;

  /* Encoder thread only: when the last keyframe was forced. */
  GstSegment encoder_segment;
  GstClockTime last_forced_keyframe;

  std::mutex lock;              /* everything below */
  std::deque<EncodedFrame> ring;
  guint64 ring_bytes = 0;
  GstCaps *ring_caps = nullptr;
  std::list<Clip> clips;
  std::list<WrittenClip> written;
  guint64 frames_encoded = 0;
  guint64 clips_written = 0;
  guint64 clips_failed = 0;
};

static GstClockTime
seconds_to_clock (gdouble s)
{
  return s <= 0 ? 0 : (GstClockTime) (s * GST_SECOND + 0.5);
}

gchar *
ppd_clip_recorder_drive_prefix (void)
{
  GDateTime *now = g_date_time_new_now_local ();
  gchar *prefix = g_date_time_format (now, "drive-%Y%m%d-%H%M%S-");
  g_date_time_unref (now);
  return prefix;
}

void
ppd_clip_recorder_check_folder (GstElement * element, const gchar * folder)
{
  if (g_mkdir_with_parents (folder, 0755) != 0 || g_access (folder, W_OK) != 0) {
    const int err = errno;
    GST_ELEMENT_WARNING (element, RESOURCE, OPEN_WRITE,
        ("Cannot write clips into \"%s\": event clips will be lost.", folder),
        ("%s", g_strerror (err)));
  }
}

void
ppd_clip_recorder_settings_init (PpdClipRecorderSettings * s)
{
  s->folder = "clips";
  s->file_prefix = "";
  s->pre_roll = 5;
  s->post_roll = 5;
  s->keyframe_interval = 1;
  s->bitrate = 1000000;
  s->max_width = 640;
  s->ring_duration = 70;
  s->ring_max_bytes = 32 * 1024 * 1024;
}

/* ---- the ring ---------------------------------------------------------- */

static void
ring_clear (PpdClipRecorder * rec)
{
  rec->written.clear ();
  for (EncodedFrame & f : rec->ring)
    gst_buffer_unref (f.buffer);
  rec->ring.clear ();
  rec->ring_bytes = 0;
}

static void
ring_drop_front (PpdClipRecorder * rec, size_t n)
{
  for (size_t i = 0; i < n; i++) {
    rec->ring_bytes -= rec->ring.front ().size;
    gst_buffer_unref (rec->ring.front ().buffer);
    rec->ring.pop_front ();
  }
}

/* Drops whole keyframe groups from the front while what stays still spans
 * ring_duration, or while the ring is over its byte bound. The ring thus
 * always starts at a keyframe, and any request whose pre-roll begins within
 * ring_duration of the newest frame finds a keyframe at or before it. */
static void
ring_trim (PpdClipRecorder * rec)
{
  for (;;) {
    size_t next_key = 0;
    for (size_t i = 1; i < rec->ring.size () && !next_key; i++)
      if (rec->ring[i].keyframe)
        next_key = i;
    if (!next_key)
      break;
    const GstClockTime newest = rec->ring.back ().running;
    const bool long_enough = newest - rec->ring[next_key].running >= rec->ring_duration;
    if (!long_enough && rec->ring_bytes <= rec->ring_max_bytes)
      break;
    ring_drop_front (rec, next_key);
  }
  /* A written clip whose first frame left the ring can no longer be rewritten whole. */
  rec->written.remove_if ([rec](const WrittenClip & w) {
        return rec->ring.empty () || rec->ring.front ().running > w.first_running;
      });
  /* One group alone over the bound (keyframes not coming): start again at
   * the next keyframe rather than grow. */
  if (rec->ring_bytes > rec->ring_max_bytes) {
    GST_WARNING ("one keyframe group is over %" G_GUINT64_FORMAT " bytes; ring cleared",
        rec->ring_max_bytes);
    ring_clear (rec);
  }
}

/* ---- clip planning (requests) ------------------------------------------ */

static void
clip_update_wanted (PpdClipRecorder * rec, Clip & c)
{
  gint64 start = G_MAXINT64, end = G_MININT64;
  for (const EventSpan & e : c.events) {
    start = std::min (start, (gint64) e.start - (gint64) rec->pre_roll);
    end = std::max (end, (gint64) e.end + (gint64) rec->post_roll);
  }
  c.want_start = start;
  c.want_end = end;
}

static bool
intervals_touch (gint64 a0, gint64 a1, gint64 b0, gint64 b1)
{
  return a0 <= b1 && b0 <= a1;
}

/* Folds clips whose wanted intervals overlap into one, as long as at most
 * one of them is already being written (an open clip cannot take in video
 * from before its first frame, but it can take the other's events and end). */
static void
clips_merge (PpdClipRecorder * rec)
{
  for (;;) {
    auto into = rec->clips.end (), from = rec->clips.end ();
    for (auto a = rec->clips.begin (); a != rec->clips.end () && from == rec->clips.end (); ++a) {
      for (auto b = std::next (a); b != rec->clips.end (); ++b) {
        if ((a->open && b->open) ||
            !intervals_touch (a->want_start, a->want_end, b->want_start, b->want_end))
          continue;
        /* The open one, else one that rewrites a written clip, keeps its file. */
        const bool b_first = b->open || (!a->open && b->replaces && !a->replaces);
        into = b_first ? b : a;
        from = b_first ? a : b;
        break;
      }
    }
    if (from == rec->clips.end ())
      return;
    into->events.insert (into->events.end (), from->events.begin (), from->events.end ());
    clip_update_wanted (rec, *into);
    rec->clips.erase (from);
  }
}

void
ppd_clip_recorder_request (PpdClipRecorder * rec, guint64 event_id,
    GstClockTime start, GstClockTime end, gboolean complete)
{
  if (!GST_CLOCK_TIME_IS_VALID (start)) {
    GST_WARNING ("event %" G_GUINT64_FORMAT " has no start time: no clip", event_id);
    return;
  }
  if (!GST_CLOCK_TIME_IS_VALID (end) || end < start)
    end = start;

  std::lock_guard<std::mutex> hold (rec->lock);
  /* An update of an event already planned moves its span. */
  for (Clip & c : rec->clips) {
    for (EventSpan & e : c.events) {
      if (e.id != event_id)
        continue;
      e.start = start;
      e.end = end;
      e.complete = complete;
      clip_update_wanted (rec, c);
      clips_merge (rec);
      return;
    }
  }
  Clip fresh;
  fresh.events.push_back ({event_id, start, end, complete != FALSE});
  clip_update_wanted (rec, fresh);
  for (auto w = rec->written.begin (); w != rec->written.end (); ++w) {
    if (!intervals_touch (w->want_start, w->want_end, fresh.want_start, fresh.want_end))
      continue;
    GST_DEBUG ("event %" G_GUINT64_FORMAT " overlaps %s: rewriting it", event_id, w->path.c_str ());
    /* The written clip's events first, but this one (an update) as it is now. */
    for (auto e = w->events.rbegin (); e != w->events.rend (); ++e)
      if (e->id != event_id)
        fresh.events.insert (fresh.events.begin (), *e);
    fresh.path = w->path;
    fresh.replaces = true;
    clip_update_wanted (rec, fresh);
    rec->written.erase (w);
    break;
  }
  GST_DEBUG ("event %" G_GUINT64_FORMAT ": %" GST_TIME_FORMAT " - %" GST_TIME_FORMAT,
      event_id, GST_TIME_ARGS (start), GST_TIME_ARGS (end));
  rec->clips.push_back (std::move (fresh));
  clips_merge (rec);
}

/* ---- writing clips (encoder thread, under the lock) -------------------- */

static std::string
clip_file_name (PpdClipRecorder * rec, const Clip & c)
{
  gchar *base = g_strdup_printf ("%sevent-%" G_GUINT64_FORMAT, rec->file_prefix.c_str (),
      c.events.front ().id);
  std::string path;
  /* Never overwrite: a folder may hold many drives' clips. */
  for (int n = 1;; n++) {
    gchar *name = n == 1 ? g_strdup_printf ("%s.webm", base) :
        g_strdup_printf ("%s-%d.webm", base, n);
    gchar *p = g_build_filename (rec->folder.c_str (), name, NULL);
    path = p;
    g_free (p);
    g_free (name);
    if ((!g_file_test (path.c_str (), G_FILE_TEST_EXISTS) &&
            !g_file_test ((path + ".part").c_str (), G_FILE_TEST_EXISTS)) || n > 1000)
      break;
  }
  g_free (base);
  return path;
}

/* An error message of a clip's writer as the user should read it: a full
 * disk said in those words (filesink's own text is "No space left on the
 * resource."), anything else with its details. */
static std::string
error_text (GstMessage * m)
{
  GError *err = NULL;
  gchar *dbg = NULL;
  gst_message_parse_error (m, &err, &dbg);
  std::string text;
  if (g_error_matches (err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_NO_SPACE_LEFT))
    text = "no space left on device";
  else {
    text = err->message;
    if (dbg)
      text += std::string (" (") + dbg + ")";
  }
  g_clear_error (&err);
  g_free (dbg);
  return text;
}

static std::string
first_bus_error (GstElement * pipeline, const char *otherwise = "unknown error")
{
  std::string text = otherwise;
  GstBus *bus = gst_element_get_bus (pipeline);
  if (GstMessage * m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR)) {
    text = error_text (m);
    gst_message_unref (m);
  }
  gst_object_unref (bus);
  return text;
}

/* appsrc ! webmmux ! filesink: the encoded frames go into the file as they
 * are, so a clip costs a mux, never a second encode. The file is written as
 * PATH.part and renamed when finished: a reader of PATH never sees half a
 * clip, and a rewrite replaces the old one whole. */
static bool
clip_start_writer (PpdClipRecorder * rec, Clip & c)
{
  if (c.path.empty ())
    c.path = clip_file_name (rec, c);
  GstElement *pipeline = gst_pipeline_new (NULL);
  GstElement *src = gst_element_factory_make ("appsrc", NULL);
  GstElement *mux = gst_element_factory_make ("webmmux", NULL);
  GstElement *sink = gst_element_factory_make ("filesink", NULL);
  if (!src || !mux || !sink) {
    c.error = "appsrc, webmmux or filesink missing (gst-plugins-base and -good)";
    for (GstElement *e : { src, mux, sink })
      if (e)
        gst_object_unref (gst_object_ref_sink (e));
    gst_object_unref (pipeline);
    return false;
  }
  g_object_set (src, "caps", rec->ring_caps, "format", GST_FORMAT_TIME,
      "block", TRUE, "max-bytes", (guint64) CLIP_QUEUE_BYTES, NULL);
  g_object_set (mux, "writing-app", "ppd", NULL);
  g_object_set (sink, "location", (c.path + ".part").c_str (), "sync", FALSE, "async", FALSE, NULL);
  gst_bin_add_many (GST_BIN (pipeline), src, mux, sink, NULL);
  if (!gst_element_link_many (src, mux, sink, NULL)) {
    c.error = "cannot link appsrc ! webmmux ! filesink for the encoded caps";
    gst_object_unref (pipeline);
    return false;
  }
  if (gst_element_set_state (pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    c.error = first_bus_error (pipeline);
    gst_element_set_state (pipeline, GST_STATE_NULL);
    gst_object_unref (pipeline);
    return false;
  }
  c.pipeline = pipeline;
  c.src = src;
  GST_INFO ("clip %s started", c.path.c_str ());
  return true;
}

static void
clip_push (Clip & c, const EncodedFrame & f)
{
  if (!GST_CLOCK_TIME_IS_VALID (c.first_running)) {
    c.first_running = f.running;
    c.first_stream = f.stream;
  }
  const GstClockTime dur = GST_CLOCK_TIME_IS_VALID (f.duration) ? f.duration : 0;
  c.end_running = f.running + dur;
  c.end_stream = GST_CLOCK_TIME_IS_VALID (f.stream) ? f.stream + dur : GST_CLOCK_TIME_NONE;
  c.frames++;
  c.bytes += f.size;
  if (!c.pipeline)
    return;
  /* A copy shares the ring's memory; only the timestamps differ: each clip
   * starts at 0, as players expect. */
  GstBuffer *b = gst_buffer_copy (f.buffer);
  GST_BUFFER_PTS (b) = f.running - c.first_running;
  GST_BUFFER_DTS (b) = GST_BUFFER_PTS (b);
  const GstFlowReturn ret = gst_app_src_push_buffer (GST_APP_SRC (c.src), b);
  if (ret != GST_FLOW_OK && c.error.empty ())
    c.error = first_bus_error (c.pipeline,
        (std::string ("writing the clip stopped: ") + gst_flow_get_name (ret)).c_str ());
}

/* Opens clip `c` now that the ring reaches its start: writes the ring from
 * the last keyframe at or before the start (so the pre-roll is whole), up to
 * the clip's end. */
static void
clip_open (PpdClipRecorder * rec, Clip & c)
{
  c.open = true;
  if (!clip_start_writer (rec, c))
    return;
  size_t from = 0;
  for (size_t i = 0; i < rec->ring.size (); i++)
    if (rec->ring[i].keyframe && (gint64) rec->ring[i].running <= c.want_start)
      from = i;
  const bool growing = !c.all_complete ();
  for (size_t i = from; i < rec->ring.size (); i++)
    if ((gint64) rec->ring[i].running <= c.want_end || growing)
      clip_push (c, rec->ring[i]);
}

/* Ends clip `c`: finishes the file, or removes it on error. */
static FinishedClip
clip_close (PpdClipRecorder * rec, Clip & c, bool cut_short)
{
  if (c.pipeline) {
    gst_app_src_end_of_stream (GST_APP_SRC (c.src));
    GstBus *bus = gst_element_get_bus (c.pipeline);
    GstMessage *m = gst_bus_timed_pop_filtered (bus, CLIP_CLOSE_TIMEOUT,
        (GstMessageType) (GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
    if (!m && c.error.empty ())
      c.error = "the clip file was not finished in time";
    if (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR && c.error.empty ())
      c.error = error_text (m);
    if (m)
      gst_message_unref (m);
    gst_object_unref (bus);
    gst_element_set_state (c.pipeline, GST_STATE_NULL);
    gst_object_unref (c.pipeline);
    c.pipeline = NULL;
    c.src = NULL;
  }
  if (c.error.empty () && c.frames == 0)
    c.error = "the events ended before the oldest video kept (ring-duration)";
  const std::string part = c.path + ".part";
  if (c.error.empty () && g_rename (part.c_str (), c.path.c_str ()) != 0)
    c.error = std::string ("cannot rename the finished clip: ") + g_strerror (errno);
  if (!c.error.empty () && !c.path.empty ())
    g_unlink (part.c_str ());
  if (c.error.empty ())
    rec->written.push_back ({c.path, c.events, c.want_start, c.want_end, c.first_running});

  FinishedClip f;
  f.path = c.path;
  for (const EventSpan & e : c.events)
    f.event_ids.push_back (e.id);
  f.start_running = c.first_running;
  f.end_running = c.end_running;
  f.start_stream = c.first_stream;
  f.end_stream = c.end_stream;
  f.frames = c.frames;
  f.bytes = c.bytes;
  f.pre_roll_short = !GST_CLOCK_TIME_IS_VALID (c.first_running) ||
      (gint64) c.first_running > c.want_start;
  /* Cut short means something ended the clip before the frame after its
   * end came; it only lost post-roll if that came before the wanted end. */
  f.post_roll_short = cut_short && (!GST_CLOCK_TIME_IS_VALID (c.end_running) ||
      (gint64) c.end_running < c.want_end);
  f.replaces = c.replaces;
  f.error = c.error;
  if (f.error.empty ())
    rec->clips_written++;
  else
    rec->clips_failed++;
  GST_INFO ("clip %s: %" G_GUINT64_FORMAT " frames, %" GST_TIME_FORMAT " - %"
      GST_TIME_FORMAT "%s%s", c.path.c_str (), c.frames, GST_TIME_ARGS (c.first_running),
      GST_TIME_ARGS (c.end_running), f.error.empty () ? "" : ", failed: ", f.error.c_str ());
  return f;
}

/* Writes every clip now with what the ring holds and ends it: EOS, a
 * flush, a format change, stopping. */
static void
clips_finish_all (PpdClipRecorder * rec, std::vector<FinishedClip> &finished)
{
  for (Clip & c : rec->clips) {
    if (!c.open)
      clip_open (rec, c);
    finished.push_back (clip_close (rec, c, true));
  }
  rec->clips.clear ();
}

/* Ends the clips being written, cut short: a flush or a format change. */
static void
clips_close_open (PpdClipRecorder * rec, std::vector<FinishedClip> &finished)
{
  for (auto it = rec->clips.begin (); it != rec->clips.end ();) {
    if (it->open) {
      finished.push_back (clip_close (rec, *it, true));
      it = rec->clips.erase (it);
    } else {
      ++it;
    }
  }
}

static void
report (PpdClipRecorder * rec, const std::vector<FinishedClip> &finished)
{
  for (const FinishedClip & f : finished) {
    GError *err = f.error.empty () ? NULL :
        g_error_new_literal (GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_WRITE, f.error.c_str ());
    PpdClipInfo info = {
      { f.path.c_str (), f.start_running, f.end_running, f.start_stream, f.end_stream,
        f.frames, f.bytes, f.pre_roll_short, f.post_roll_short, f.replaces },
      (guint) f.event_ids.size (), f.event_ids.data (), err
    };
    if (rec->done)
      rec->done (&info, rec->user_data);
    g_clear_error (&err);
  }
}

/* ---- the encoder side ------------------------------------------------- */

static void
handle_frame (PpdClipRecorder * rec, GstSample * sample, std::vector<FinishedClip> &finished)
{
  GstBuffer *buf = gst_sample_get_buffer (sample);
  GstCaps *caps = gst_sample_get_caps (sample);
  const GstSegment *seg = gst_sample_get_segment (sample);
  if (!buf || !caps || !seg || seg->format != GST_FORMAT_TIME)
    return;
  const GstClockTime pts = GST_BUFFER_PTS (buf);
  const GstClockTime running = gst_segment_to_running_time (seg, GST_FORMAT_TIME, pts);
  if (!GST_CLOCK_TIME_IS_VALID (running))
    return;                     /* outside the segment, or no time: nowhere to put it */

  if (!rec->ring_caps || !gst_caps_is_equal (rec->ring_caps, caps)) {
    /* A new format cannot go on in the same file: close what is open. */
    if (rec->ring_caps)
      clips_close_open (rec, finished);
    ring_clear (rec);
    gst_caps_replace (&rec->ring_caps, caps);
  }
  rec->frames_encoded++;

  const bool keyframe = !GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT);
  if (rec->ring.empty () && !keyframe)
    return;                     /* undecodable without the keyframe before it */
  EncodedFrame f = { gst_buffer_ref (buf), running,
    gst_segment_to_stream_time (seg, GST_FORMAT_TIME, pts), GST_BUFFER_DURATION (buf),
    keyframe, gst_buffer_get_size (buf)
  };
  rec->ring.push_back (f);
  rec->ring_bytes += f.size;
  ring_trim (rec);
  if (rec->ring.empty ())
    return;

  for (auto it = rec->clips.begin (); it != rec->clips.end ();) {
    Clip & c = *it;
    /* An event not complete yet may still grow: its clip goes on. */
    const bool growing = !c.all_complete ();
    if (!c.open && (gint64) running >= c.want_start) {
      clip_open (rec, c);       /* the ring's frames up to this one */
    } else if (c.open && ((gint64) running <= c.want_end || growing)) {
      clip_push (c, f);
    }
    if (c.open && (gint64) running > c.want_end && !growing) {
      finished.push_back (clip_close (rec, c, false));
      it = rec->clips.erase (it);
    } else {
      ++it;
    }
  }
}

static GstFlowReturn
on_new_sample (GstAppSink * sink, gpointer data)
{
  PpdClipRecorder *rec = (PpdClipRecorder *) data;
  GstSample *sample = gst_app_sink_pull_sample (sink);
  if (!sample)
    return GST_FLOW_FLUSHING;
  std::vector<FinishedClip> finished;
  {
    std::lock_guard<std::mutex> hold (rec->lock);
    handle_frame (rec, sample, finished);
  }
  gst_sample_unref (sample);
  report (rec, finished);
  return GST_FLOW_OK;
}

static void
on_eos (GstAppSink * sink, gpointer data)
{
  /* Runs before the appsink posts EOS: the clips are on disk, and reported,
   * before the application hears of the end. */
  ppd_clip_recorder_finish ((PpdClipRecorder *) data);
}

/* A seek flushes: the ring's frames no longer lead to what comes next. */
static GstPadProbeReturn
on_sink_event (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  PpdClipRecorder *rec = (PpdClipRecorder *) data;
  GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
  if (GST_EVENT_TYPE (ev) == GST_EVENT_FLUSH_STOP) {
    std::vector<FinishedClip> finished;
    {
      std::lock_guard<std::mutex> hold (rec->lock);
      clips_close_open (rec, finished);
      ring_clear (rec);
    }
    report (rec, finished);
  }
  return GST_PAD_PROBE_OK;
}

/* Forces a keyframe whenever keyframe_interval of running time has passed
 * since the last forced one: by time, not frame count, so that live sources
 * with a varying rate keep the pre-roll whole. */
static GstPadProbeReturn
force_keyframes (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  PpdClipRecorder *rec = (PpdClipRecorder *) data;
  if (!(info->type & GST_PAD_PROBE_TYPE_BUFFER)) {
    GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
    if (GST_EVENT_TYPE (ev) == GST_EVENT_SEGMENT)
      gst_event_copy_segment (ev, &rec->encoder_segment);
    else if (GST_EVENT_TYPE (ev) == GST_EVENT_FLUSH_STOP)
      rec->last_forced_keyframe = GST_CLOCK_TIME_NONE;
    return GST_PAD_PROBE_OK;
  }
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  if (rec->encoder_segment.format != GST_FORMAT_TIME)
    return GST_PAD_PROBE_OK;
  const GstClockTime running = gst_segment_to_running_time (&rec->encoder_segment,
      GST_FORMAT_TIME, GST_BUFFER_PTS (buf));
  if (!GST_CLOCK_TIME_IS_VALID (running))
    return GST_PAD_PROBE_OK;
  const GstClockTime last = rec->last_forced_keyframe;
  if (GST_CLOCK_TIME_IS_VALID (last) && running >= last && running < last + rec->keyframe_interval)
    return GST_PAD_PROBE_OK;
  rec->last_forced_keyframe = running;
  gst_pad_send_event (pad, gst_video_event_new_downstream_force_key_unit (GST_BUFFER_PTS (buf),
          gst_segment_to_stream_time (&rec->encoder_segment, GST_FORMAT_TIME,
              GST_BUFFER_PTS (buf)), running, FALSE, 0));
  return GST_PAD_PROBE_OK;
}

/* Sets the encoded frame size for each new input format, before the scaler
 * negotiates it: square pixels, the picture's shape kept, no wider than
 * max_width, even sizes for I420. (A width range in the caps filter leaves
 * the height to the scaler's fixation, which kept the input height for
 * some sources: 1280x720 became 640x720.) */
static GstPadProbeReturn
choose_size (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  PpdClipRecorder *rec = (PpdClipRecorder *) data;
  GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
  if (GST_EVENT_TYPE (ev) != GST_EVENT_CAPS)
    return GST_PAD_PROBE_OK;
  GstCaps *in = NULL;
  gst_event_parse_caps (ev, &in);
  GstVideoInfo vi;
  if (!gst_video_info_from_caps (&vi, in) || vi.width <= 0 || vi.height <= 0)
    return GST_PAD_PROBE_OK;
  const double display_width = (double) vi.width * MAX (vi.par_n, 1) / MAX (vi.par_d, 1);
  double width = display_width;
  if (rec->max_width > 0 && width > rec->max_width)
    width = rec->max_width;
  const double height = vi.height * width / display_width;
  const gint w = MAX (2, ((gint) (width + 0.5)) & ~1);
  const gint h = MAX (2, ((gint) (height + 0.5)) & ~1);
  GstCaps *out = gst_caps_new_simple ("video/x-raw", "format", G_TYPE_STRING, "I420",
      "width", G_TYPE_INT, w, "height", G_TYPE_INT, h,
      "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1, NULL);
  GST_DEBUG ("input %dx%d, encoding %dx%d", vi.width, vi.height, w, h);
  g_object_set (rec->size_filter, "caps", out, NULL);
  gst_caps_unref (out);
  return GST_PAD_PROBE_OK;
}

/* ---- life cycle ------------------------------------------------------- */

static GstElement *
make (const char *factory, GstElement * bin, bool &ok)
{
  GstElement *e = gst_element_factory_make (factory, NULL);
  if (!e) {
    GST_ERROR ("element %s missing", factory);
    ok = false;
    return NULL;
  }
  gst_bin_add (GST_BIN (bin), e);
  return e;
}

PpdClipRecorder *
ppd_clip_recorder_new (const PpdClipRecorderSettings * s, PpdClipDoneFunc done,
    gpointer user_data)
{
  static gsize debug_once = 0;
  if (g_once_init_enter (&debug_once)) {
    GST_DEBUG_CATEGORY_INIT (ppd_clip_recorder_debug, "ppdcliprecorder", 0,
        "ppd event clip recorder");
    g_once_init_leave (&debug_once, 1);
  }

  PpdClipRecorder *rec = new PpdClipRecorder ();
  rec->folder = s->folder ? s->folder : ".";
  rec->file_prefix = s->file_prefix ? s->file_prefix : "";
  rec->pre_roll = seconds_to_clock (s->pre_roll);
  rec->post_roll = seconds_to_clock (s->post_roll);
  rec->keyframe_interval = std::max (seconds_to_clock (s->keyframe_interval), (GstClockTime) GST_MSECOND);
  /* The ring must at least hold a pre-roll and the keyframe group it starts in. */
  rec->ring_duration = std::max (seconds_to_clock (s->ring_duration),
      rec->pre_roll + rec->keyframe_interval);
  rec->ring_max_bytes = s->ring_max_bytes;
  rec->done = done;
  rec->user_data = user_data;
  gst_segment_init (&rec->encoder_segment, GST_FORMAT_UNDEFINED);
  rec->last_forced_keyframe = GST_CLOCK_TIME_NONE;

  bool ok = true;
  rec->bin = gst_bin_new ("clip-recorder");
  gst_object_ref_sink (rec->bin);
  GstElement *queue = make ("queue", rec->bin, ok);
  GstElement *convert = make ("videoconvert", rec->bin, ok);
  GstElement *scale = make ("videoscale", rec->bin, ok);
  GstElement *filter = make ("capsfilter", rec->bin, ok);
  rec->encoder = make ("vp8enc", rec->bin, ok);
  rec->appsink = make ("appsink", rec->bin, ok);
  if (!ok) {
    ppd_clip_recorder_free (rec);
    return NULL;
  }

  rec->size_filter = filter;
  rec->max_width = s->max_width;
  GstCaps *caps = gst_caps_from_string ("video/x-raw,format=I420,pixel-aspect-ratio=1/1");
  g_object_set (filter, "caps", caps, NULL);
  gst_caps_unref (caps);
  GstPad *scale_sink = gst_element_get_static_pad (scale, "sink");
  gst_pad_add_probe (scale_sink, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, choose_size, rec, NULL);
  gst_object_unref (scale_sink);
  /* Realtime, fastest settings: the recorder runs beside the analysis on
   * every frame of the drive. cpu-used 16, VP8's fastest: with 8 the ring
   * cost the whole 1280x720 pipeline 25.9 -> 30.6 fps (one pair of runs,
   * CPU 60 -> 49 ms a frame; tools/ppd-bench-pipeline), and 640-wide clips
   * look the same at the same bitrate. Keyframes come from
   * force_keyframes(). */
  g_object_set (rec->encoder, "deadline", (gint64) 1, "cpu-used", 16, "threads", 1,
      "lag-in-frames", 0, "target-bitrate", (gint) MIN (s->bitrate, (guint) G_MAXINT),
      "end-usage", 1 /* cbr */, "keyframe-max-dist", 1 << 20, NULL);
  g_object_set (rec->appsink, "sync", FALSE, "enable-last-sample", FALSE,
      "max-buffers", 1, "emit-signals", FALSE, NULL);
  if (!gst_element_link_many (queue, convert, scale, filter, rec->encoder, rec->appsink, NULL)) {
    GST_ERROR ("cannot link the recorder's encoder chain");
    ppd_clip_recorder_free (rec);
    return NULL;
  }

  GstPad *qsink = gst_element_get_static_pad (queue, "sink");
  gst_element_add_pad (rec->bin, gst_ghost_pad_new ("sink", qsink));
  gst_object_unref (qsink);

  GstPad *esink = gst_element_get_static_pad (rec->encoder, "sink");
  rec->keyframe_probe = gst_pad_add_probe (esink, (GstPadProbeType)
      (GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM |
          GST_PAD_PROBE_TYPE_EVENT_FLUSH), force_keyframes, rec, NULL);
  gst_object_unref (esink);
  GstPad *asink = gst_element_get_static_pad (rec->appsink, "sink");
  rec->flush_probe = gst_pad_add_probe (asink, GST_PAD_PROBE_TYPE_EVENT_FLUSH,
      on_sink_event, rec, NULL);
  gst_object_unref (asink);

  GstAppSinkCallbacks cb = { };
  cb.eos = on_eos;
  cb.new_sample = on_new_sample;
  gst_app_sink_set_callbacks (GST_APP_SINK (rec->appsink), &cb, rec, NULL);
  return rec;
}

GstElement *
ppd_clip_recorder_get_bin (PpdClipRecorder * rec)
{
  return rec->bin;
}

void
ppd_clip_recorder_finish (PpdClipRecorder * rec)
{
  std::vector<FinishedClip> finished;
  {
    std::lock_guard<std::mutex> hold (rec->lock);
    clips_finish_all (rec, finished);
  }
  report (rec, finished);
}

void
ppd_clip_recorder_get_stats (PpdClipRecorder * rec, PpdClipRecorderStats * st)
{
  std::lock_guard<std::mutex> hold (rec->lock);
  st->ring_frames = rec->ring.size ();
  st->ring_bytes = rec->ring_bytes;
  st->ring_span = rec->ring.empty () ? 0 : rec->ring.back ().running - rec->ring.front ().running;
  st->frames_encoded = rec->frames_encoded;
  st->clips_written = rec->clips_written;
  st->clips_failed = rec->clips_failed;
  st->open_clips = 0;
  st->pending_clips = 0;
  for (const Clip & c : rec->clips)
    (c.open ? st->open_clips : st->pending_clips)++;
}

void
ppd_clip_recorder_free (PpdClipRecorder * rec)
{
  if (!rec)
    return;
  if (rec->appsink) {
    /* The bin may outlive us in its parent: nothing in it may call us again. */
    GstAppSinkCallbacks none = { };
    gst_app_sink_set_callbacks (GST_APP_SINK (rec->appsink), &none, NULL, NULL);
    GstPad *asink = gst_element_get_static_pad (rec->appsink, "sink");
    if (rec->flush_probe)
      gst_pad_remove_probe (asink, rec->flush_probe);
    gst_object_unref (asink);
  }
  if (rec->encoder && rec->keyframe_probe) {
    GstPad *esink = gst_element_get_static_pad (rec->encoder, "sink");
    gst_pad_remove_probe (esink, rec->keyframe_probe);
    gst_object_unref (esink);
  }
  ppd_clip_recorder_finish (rec);
  {
    std::lock_guard<std::mutex> hold (rec->lock);
    ring_clear (rec);
    gst_caps_replace (&rec->ring_caps, NULL);
  }
  if (rec->bin)
    gst_object_unref (rec->bin);
  delete rec;
}
