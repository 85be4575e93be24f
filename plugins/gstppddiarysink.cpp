/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppddiarysink
 * @title: ppddiarysink
 *
 * Writes the personal driving diary (paper Figures 1 and 18) of the drive it
 * sees into an SQLite database of many drives, or a fleet's PostgreSQL
 * database (docs/diary.md, docs/fleet.md): the drive, the ego trajectory of
 * #PpdEgoMotionMeta, the events of #PpdEventMeta and of `ppd-event` custom
 * events, the tracks an event names as actors, the gaps of `ppd-gap` custom
 * events and, with #GstPpdDiarySink:clip-folder, a WebM clip of every event
 * (ppddiaryclips.h; it then takes raw video). Clips made elsewhere come in
 * through the #GstPpdDiarySink::add-clip action signal or a `ppd-clip`
 * custom event.
 *
 * An adapter: the metas go to a ppd::diary::DriveRecorder
 * (lib/ppd/diary/recorder.hpp), which decides what is stored and when,
 * through a writer thread that retries what fails, so that the diary never
 * holds a frame up; a storage failure is a warning and the video goes on.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 ... ! ppdevents ! ppddiarysink location=out/diary.db clip-folder=out/clips
 * ]| adds the drive to out/diary.db with a clip of every event in out/clips.
 */
#include "gstppddiarysink.h"

#include "ppdclock.h"
#include "ppddiaryclips.h"
#include "ppddiarymeta.h"
#include "ppddiarynotices.h"
#include "ppdelement.h"
#include "ppdproperties.h"
#include "ppdvehicle.h"

#include "ppd/diary/recorder.hpp"

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>

GST_DEBUG_CATEGORY (gst_ppd_diary_sink_debug);
#define GST_CAT_DEFAULT gst_ppd_diary_sink_debug

namespace diary = ppd::diary;

enum {
  PROP_0, PROP_LOCATION, PROP_SAMPLE_INTERVAL, PROP_SAMPLE_DISTANCE, PROP_COMMIT_INTERVAL,
  PROP_MAX_SIZE, PROP_DRIVE_ID, PROP_CLIP_FOLDER, PROP_PRE_ROLL, PROP_POST_ROLL,
  PROP_VEHICLE, PROP_DRIVER, PROP_DRAIN_TIMEOUT,
};

enum { SIGNAL_ADD_CLIP, LAST_SIGNAL };
static guint signals[LAST_SIGNAL];

/* What the element keeps while running; `lock` guards the recorder, since
 * clips come from the clip recorder's thread and add-clip from any. */
struct DiarySinkState {
  std::mutex lock;
  std::unique_ptr < diary::DriveRecorder > recorder;
  bool drained = false;         /* EOS waited for the writer (or gave up waiting) */
  std::string tag_uri;
  PpdClock clock;
  std::string location, vehicle, driver;
  double drain_timeout = 30;
};

struct _GstPpdDiarySink {
  GstBaseSink parent;

  /* properties, under the object lock */
  gchar *location, *clip_folder, *vehicle, *driver;
  gdouble sample_interval, sample_distance, commit_interval, pre_roll, post_roll, drain_timeout;
  guint64 max_size;

  DiarySinkState *state;
  /* Set and cleared under the object lock, so that a caps query from any
   * thread sees a whole one; used without it by the streaming thread. */
  DiaryClipFeed *clips;
};

G_DEFINE_TYPE (GstPpdDiarySink, gst_ppd_diary_sink, GST_TYPE_BASE_SINK);
GST_ELEMENT_REGISTER_DEFINE (ppddiarysink, "ppddiarysink", GST_RANK_NONE,
    GST_TYPE_PPD_DIARY_SINK);

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);

/* The drive the recorder writes; under the recorder's lock, since clips
 * come from the clip recorder's thread. */
static void
read_drive_id (GObject * object, GValue * value)
{
  DiarySinkState *st = GST_PPD_DIARY_SINK (object)->state;
  gint64 id = 0;
  if (st) {
    std::lock_guard < std::mutex > g (st->lock);
    if (st->recorder)
      id = st->recorder->driveId ();
  }
  g_value_set_int64 (value, id);
}

#define SINK(member) PPD_MEMBER (GstPpdDiarySink, member)
/* Described in docs/diary.md. */
static const PpdProperty properties[] = {
  ppd_property_string (PROP_LOCATION, "location", "Location", "SQLite diary file (created when "
      "missing) or postgresql:// URI to add the drive to", SINK (location), "diary.db"),
  ppd_property_string (PROP_CLIP_FOLDER, "clip-folder", "Clip folder",
      "Folder to write a WebM clip of every event into (empty: no clips)",
      SINK (clip_folder), NULL),
  ppd_property_string (PROP_VEHICLE, "vehicle", "Vehicle",
      "The car, stored on the drive (default: the host name)", SINK (vehicle), NULL),
  ppd_property_string (PROP_DRIVER, "driver", "Driver",
      "Who drives, stored on the drive (default: not known)", SINK (driver), NULL),
  ppd_property_number (PROP_SAMPLE_INTERVAL, "sample-interval", "Sample interval",
      "A trajectory sample at least every this many seconds",
      SINK (sample_interval), 0.01, 60.0, 0.5),
  ppd_property_number (PROP_SAMPLE_DISTANCE, "sample-distance", "Sample distance",
      "A trajectory sample at least every this many metres travelled", SINK (sample_distance),
      0.1, 10000.0, 5.0),
  ppd_property_number (PROP_COMMIT_INTERVAL, "commit-interval", "Commit interval",
      "Seconds of running time between trajectory commits",
      SINK (commit_interval), 0.0, 600.0, 2.0),
  ppd_property_number (PROP_PRE_ROLL, "pre-roll", "Pre-roll",
      "Seconds of video before the event's start in its clip", SINK (pre_roll), 0, 60, 5.0),
  ppd_property_number (PROP_POST_ROLL, "post-roll", "Post-roll",
      "Seconds of video after the event's end in its clip", SINK (post_roll), 0, 60, 5.0),
  ppd_property_number (PROP_DRAIN_TIMEOUT, "drain-timeout", "Drain timeout",
      "Seconds to wait at the end of the stream for the diary to take what is queued",
      SINK (drain_timeout), 0.0, 3600.0, 30.0),
  ppd_property_number (PROP_MAX_SIZE, "max-size", "Maximum size",
      "Largest diary file in bytes (0: unlimited)", SINK (max_size), 0, G_MAXINT64, 0),
  ppd_property_number (PROP_DRIVE_ID, "drive-id", "Drive id",
      "Id of the drive being written (0: none yet)", ppd_no_member < gint64 > (), 0, G_MAXINT64,
      0).with_flags (PPD_PROPERTY_READONLY).read_by (read_drive_id),
};

/* A flush or a state change away from PAUSED must not wait on clips or the diary. */
static gboolean
set_unlocking (GstBaseSink * sink, bool unlocking)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  if (self->clips)
    self->clips->set_unlocking (unlocking);
  diary::DiaryWriter *w = self->state && self->state->recorder ?
      self->state->recorder->writer () : NULL;
  if (w && unlocking)
    w->interrupt ();
  else if (w)
    w->resume ();
  return TRUE;
}

/* Any caps without clips; with them, what the recorder takes (raw video). */
static GstCaps *
gst_ppd_diary_sink_get_caps (GstBaseSink * sink, GstCaps * filter)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  GST_OBJECT_LOCK (self);
  const bool want_clips = self->clip_folder && *self->clip_folder;
  GstPad *feed_pad = self->clips ? GST_PAD (gst_object_ref (self->clips->pad ())) : NULL;
  GST_OBJECT_UNLOCK (self);
  return DiaryClipFeed::sink_caps (feed_pad, want_clips, filter);
}

/* The recorder of event clips while clip-folder is set. */
static void
clips_start (GstPpdDiarySink * self, const std::string & folder, double pre_roll,
    double post_roll)
{
  if (folder.empty ())
    return;
  DiarySinkState *st = self->state;
  DiaryClipFeed *feed = DiaryClipFeed::create (GST_ELEMENT (self), folder, pre_roll, post_roll,
      st->location,[st](guint64 id, const std::string & path, GstClockTime start,
          GstClockTime end) {
        std::lock_guard < std::mutex > g (st->lock);
        st->recorder->onClip (id, {path, ppd_diary_ns (start), ppd_diary_ns (end)});
      });
  if (!feed)
    return;
  GST_OBJECT_LOCK (self);
  self->clips = feed;
  GST_OBJECT_UNLOCK (self);
  feed->play ();
}

static gboolean
gst_ppd_diary_sink_start (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  auto *st = new DiarySinkState ();
  diary::RecorderOptions options;
  GST_OBJECT_LOCK (self);
  st->location = self->location ? self->location : "";
  const gint64 max_size = (gint64) MIN (self->max_size, (guint64) G_MAXINT64);
  st->vehicle = ppd_vehicle_name (self->vehicle);
  st->driver = self->driver ? self->driver : "";
  st->drain_timeout = self->drain_timeout;
  options.sample_interval = self->sample_interval;
  options.sample_distance = self->sample_distance;
  options.commit_interval = self->commit_interval;
  const std::string folder = self->clip_folder ? self->clip_folder : "";
  const double pre_roll = self->pre_roll, post_roll = self->post_roll;
  GST_OBJECT_UNLOCK (self);
  delete self->state;
  self->state = st;

  diary::OpenedWriter opened;
  if (st->location.empty ()) {
    GST_ELEMENT_WARNING (self, RESOURCE, NOT_FOUND,
        ("No diary location set: the drive is not being saved."), (NULL));
  } else {
    opened = diary::openWriter (st->location, max_size,[self](const diary::WriterNotice & n) {
          ppd_diary_writer_notice (GST_ELEMENT (self), self->state->location, n);
        });
    if (opened.refused) {
      /* Someone else's file, damaged or newer: an error now, while the
       * user can still point at the right file. */
      ppd_diary_refused (GST_ELEMENT (self), st->location, opened.error->what ());
      delete st;
      self->state = NULL;
      return FALSE;
    }
    /* A location that cannot be written loses the diary of this run; a
     * lock or a server down is retried by the writer. */
    if (opened.error)
      ppd_diary_storage_failed (GST_ELEMENT (self), st->location, opened.error->kind (),
          opened.error->what (), "the drive");
    else
      GST_INFO_OBJECT (self, "diary %s, schema %d", st->location.c_str (),
          diary::Diary::kSchemaVersion);
  }
  st->recorder = std::make_unique < diary::DriveRecorder > (std::move (opened.writer), options);
  clips_start (self, folder, pre_roll, post_roll);
  return TRUE;
}

#define MS(seconds) std::chrono::milliseconds ((gint64) ((seconds) * 1000))

static gboolean
gst_ppd_diary_sink_stop (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;
  if (!st)
    return TRUE;
  /* First, while the writer runs: the recorder stores the clips that
   * stopping finishes. */
  GST_OBJECT_LOCK (self);
  DiaryClipFeed *feed = self->clips;
  self->clips = NULL;
  GST_OBJECT_UNLOCK (self);
  delete feed;
  if (diary::DiaryWriter * writer = st->recorder->writer ()) {
    {
      std::lock_guard < std::mutex > g (st->lock);
      if (st->recorder->started ())
        st->recorder->endDrive ();
    }
    /* Stopped without EOS (or EOS gave up waiting): one more wait, then
     * what the diary has not taken is lost, and said so. */
    writer->finish (MS (st->drained ? 0 : st->drain_timeout));
    ppd_diary_unsaved (GST_ELEMENT (self), st->location, writer->counts ());
  }
  delete st;
  self->state = NULL;
  return TRUE;
}

/* An event for the diary, and for the clip recorder. Under st->lock. */
static void
take_event (GstPpdDiarySink * self, const PpdEvent & p)
{
  self->state->recorder->onEvent (ppd_diary_event (p));
  if (self->clips)
    self->clips->request (p.id, p.start_running_time, p.end_running_time, p.complete);
}

static GstFlowReturn
gst_ppd_diary_sink_render (GstBaseSink * sink, GstBuffer * buf)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;
  /* The lock is let go before the frame goes on to the clip recorder: its
   * queue may block the push, and its thread takes the lock to store clips. */
  std::unique_lock < std::mutex > g (st->lock);
  const ppd::FrameTime ft = ppd_clock_frame (st->clock, GST_ELEMENT (self), &sink->segment, buf,
      "the diary takes the frames as they come");
  const double t = ft.t;
  const GstClockTime rt = ft.untimed ? GST_CLOCK_TIME_NONE : GstClockTime (ft.ns);
  diary::DriveRecorder & recorder = *st->recorder;
  if (!recorder.started ())     /* the drive, at its first frame */
    recorder.beginDrive (ppd_diary_drive_info (GST_BASE_SINK_PAD (self), st->tag_uri,
            st->vehicle, st->driver), ppd_diary_ns (rt), ppd_diary_reference_wall_ns (buf),
        g_get_real_time () * 1000);
  if (const PpdEgoMotionMeta * ego = ppd_buffer_get_ego_motion_meta (buf))
    recorder.onPose (t, ppd_diary_pose (*ego));
  recorder.onTracks (t, ppd_diary_tracks (ppd_buffer_get_tracks_meta (buf)));
  if (const PpdEventMeta * em = ppd_buffer_get_event_meta (buf))
    for (guint i = 0; i < em->n_events; i++)
      take_event (self, em->events[i]);
  recorder.endFrame (t);
  g.unlock ();
  if (self->clips)
    self->clips->push (buf);
  return GST_FLOW_OK;
}

static gboolean
gst_ppd_diary_sink_add_clip (GstPpdDiarySink * self, guint64 event_id, const gchar * location,
    guint64 stream_start, guint64 stream_end)
{
  DiarySinkState *st = self->state;
  if (!st) {
    GST_WARNING_OBJECT (self, "add-clip while not running: ignored");
    return FALSE;
  }
  std::lock_guard < std::mutex > g (st->lock);
  return st->recorder->onClip (event_id, {location ? location : "", ppd_diary_ns (stream_start),
          ppd_diary_ns (stream_end)});
}

/* ppd-event, ppd-clip, ppd-gap and tags; at EOS, the drive's end. Under st->lock. */
static bool
take_custom_event (GstPpdDiarySink * self, GstEvent * event)
{
  DiarySinkState *st = self->state;
  ppd_clock_sink_event (st->clock, event);
  const GstStructure *s = gst_event_get_structure (event);
  const bool custom = GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM && s;
  std::vector < guint64 > clip_events;
  diary::Clip clip;
  diary::Gap gap;
  if (custom && gst_structure_has_name (s, PPD_EVENT_NAME)) {
    PpdEvent p;
    /* Events still going on at EOS come this way, just before it. */
    if (ppd_event_from_structure (s, &p))
      take_event (self, p);
  } else if (custom && ppd_diary_clip_structure (s, &clip_events, &clip)) {
    for (guint64 id : clip_events)
      st->recorder->onClip (id, clip);
  } else if (ppd_diary_gap_event (event, &gap)) {
    if (!st->recorder->onGap (gap))
      GST_WARNING_OBJECT (self, "a ppd-gap without its times: not stored");
  } else if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && st->recorder->writer ()) {
    st->recorder->endDrive ();
    return true;
  } else if (st->tag_uri.empty ()) {
    ppd_diary_location_tag (event, &st->tag_uri);
  }
  return false;
}

static gboolean
gst_ppd_diary_sink_event (GstBaseSink * sink, GstEvent * event)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;
  /* Outside the diary's lock: at EOS this waits for the clip recorder,
   * whose thread stores the clips it finishes. */
  if (self->clips)
    self->clips->forward (event);
  bool eos = false;
  if (st) {
    std::lock_guard < std::mutex > g (st->lock);
    eos = take_custom_event (self, event);
  }
  /* The application hears of the end once the drive is in the diary (or
   * the diary has not answered for drain-timeout); outside the lock, so
   * that the recorder's thread can still hand over clips. */
  if (eos) {
    diary::DiaryWriter *writer = st->recorder->writer ();
    const bool all = writer->drain (MS (st->drain_timeout));
    st->drained = true;
    if (!all)
      ppd_diary_end_late (GST_ELEMENT (self), st->location, st->drain_timeout, writer->counts ());
  }
  return GST_BASE_SINK_CLASS (gst_ppd_diary_sink_parent_class)->event (sink, event);
}

/* The properties, described in docs/diary.md ("ppddiarysink"). */
static void
gst_ppd_diary_sink_class_init (GstPpdDiarySinkClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSinkClass *sink_class = GST_BASE_SINK_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdDiarySink::state >;

  /**
   * GstPpdDiarySink::add-clip:
   * @sink: the element
   * @event_id: the event's id; @location: the clip's path
   * @stream_start: @stream_end: stream times of its first and last frame, ns
   *
   * Records a clip of an event of the drive; one before its event waits
   * for it (up to 256). Any thread. Returns: %TRUE when the clip was taken
   */
  signals[SIGNAL_ADD_CLIP] = g_signal_new_class_handler ("add-clip",
      G_TYPE_FROM_CLASS (klass), (GSignalFlags) (G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
      G_CALLBACK (gst_ppd_diary_sink_add_clip), NULL, NULL, NULL,
      G_TYPE_BOOLEAN, 4, G_TYPE_UINT64, G_TYPE_STRING, G_TYPE_UINT64, G_TYPE_UINT64);

  ppd_element_class_describe (element_class, "ppd driving diary sink", "Sink/Analyzer",
      "Stores the drive's trajectory, events and their actors in an SQLite diary",
      &sink_template, NULL);

  sink_class->start = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_start);
  sink_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_stop);
  sink_class->render = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_render);
  sink_class->event = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_event);
  sink_class->get_caps = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_get_caps);
  sink_class->unlock = GST_DEBUG_FUNCPTR (+[](GstBaseSink * s) { return set_unlocking (s, true); });
  sink_class->unlock_stop = GST_DEBUG_FUNCPTR (+[](GstBaseSink * s) {
        return set_unlocking (s, false); });

  GST_DEBUG_CATEGORY_INIT (gst_ppd_diary_sink_debug, "ppddiarysink", 0,
      "ppd driving diary sink");
}

static void
gst_ppd_diary_sink_init (GstPpdDiarySink * self)
{
  ppd_properties_init (self);
  /* A recorder, not a renderer: as fast as upstream goes (like filesink). */
  gst_base_sink_set_sync (GST_BASE_SINK (self), FALSE);
  /* Nothing reads our last frame; holding one would pin a video buffer. */
  gst_base_sink_set_last_sample_enabled (GST_BASE_SINK (self), FALSE);
}
