/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppddiarysink
 * @title: ppddiarysink
 *
 * Writes the personal driving diary (paper Figures 1 and 18) of the drive it
 * sees into an SQLite database that holds many drives (docs/diary.md), or
 * into a PostgreSQL database that a fleet's recorders share (docs/fleet.md):
 *
 * - the drive: source URI (the upstream URI query, else a `location` tag),
 *   its wall-clock start (from a #GstReferenceTimestampMeta with caps
 *   `timestamp/x-unix` or `timestamp/x-ntp` on the first buffer, else the
 *   system clock when the first buffer arrives), and the camera settings
 *   (the caps);
 * - the ego trajectory of #PpdEgoMotionMeta, subsampled every
 *   #GstPpdDiarySink:sample-interval seconds or #GstPpdDiarySink:sample-distance
 *   metres, whichever comes first, with the drive's exact distance and time
 *   stopped summed frame by frame;
 * - every event of #PpdEventMeta (and the `ppd-event` custom events ppdevents
 *   sends before EOS), inserted or updated by its id, one transaction each;
 * - the tracks of #PpdTracksMeta that an event names as actors, with their
 *   path over the last minute.
 * - the gaps in the video that `ppd-gap` custom events announce (ppdsrc
 *   sends one when it has rebuilt a lost source): from the last frame before
 *   to the first after, in their own transaction; their time is neither
 *   driving nor standing.
 *
 * The database is in WAL mode with synchronous=FULL; the trajectory is
 * committed with every event and every #GstPpdDiarySink:commit-interval
 * seconds of running time, so a crash or power cut keeps everything up to
 * the last commit. A storage failure (read-only or full location, a corrupt
 * file, a server gone) is posted as a warning, once per run of failures,
 * and the element goes on accepting buffers: the video pipeline never
 * stops for the diary.
 *
 * Nor does it wait for it: the writes are done by a thread of the sink's
 * own (a ppd::diary::DiaryWriter), which the streaming thread only hands
 * the drive, samples, events, clips and gaps to. A PostgreSQL server that
 * stops answering, or an SQLite file another program holds locked, delays
 * the diary, not the frames; what the writer could not write is kept and
 * tried again every second. At EOS the sink waits up to
 * #GstPpdDiarySink:drain-timeout for the diary to take the whole drive.
 *
 * With #GstPpdDiarySink:clip-folder set, the sink records a WebM clip of
 * every event itself: the frames it receives go on to a #PpdClipRecorder
 * (ppdcliprecorder.h, the recorder of ppdeventclips), which gets a request
 * for each event, and each finished clip is stored for its events with its
 * path relative to the diary's folder. The sink then takes the raw video
 * caps the recorder takes; without a clip folder it takes any caps.
 *
 * Clips written elsewhere (`tee ! ppdeventclips`) reach the diary through
 * the #GstPpdDiarySink::add-clip action signal or a `ppd-clip` custom
 * downstream event (fields `event-id` guint64, `location` string,
 * `stream-start` and `stream-end` guint64 nanoseconds).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! ppdodometry !
 *     ppddetect ! ppdtrack ! ppdevents ! ppddiarysink location=diary.db
 * ]| adds the drive to diary.db; `ppd-diary list diary.db` shows its events.
 * |[
 * gst-launch-1.0 ... ! ppdevents ! ppddiarysink location=out/diary.db clip-folder=out/clips
 * ]| also writes a clip of every event into out/clips, stored as `clips/...` in the diary.
 */
#include "gstppddiarysink.h"

#include "ppdcliprecorder.h"
#include "ppdgap.h"
#include "ppdvehicle.h"

#include "ppd/diary/diary.hpp"
#include "ppd/diary/writer.hpp"

#include <ppd/ppdmeta.h>

#include <glib/gstdio.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_diary_sink_debug);
#define GST_CAT_DEFAULT gst_ppd_diary_sink_debug

#define DEFAULT_LOCATION "diary.db"
#define DEFAULT_SAMPLE_INTERVAL 0.5
#define DEFAULT_SAMPLE_DISTANCE 5.0
#define DEFAULT_COMMIT_INTERVAL 2.0
#define DEFAULT_MAX_SIZE 0
#define DEFAULT_STOPPED_SPEED 0.5
#define DEFAULT_PRE_ROLL 5.0
#define DEFAULT_POST_ROLL 5.0
#define DEFAULT_DRAIN_TIMEOUT 30.0

/* At EOS the sink waits for the recorder to finish its clips (the frames
 * still queued in it are encoded first): seconds, not minutes, on any
 * machine; beyond this something is stuck, and the drive must still end. */
#define CLIP_EOS_TIMEOUT_S 120

/* A track's path is kept this long, so that an event recognised after its
 * end (ppdevents takes up to 2 s) still finds where its actors went. */
#define TRACK_HISTORY_S 60.0
#define TRACK_SAMPLE_S 0.5
/* Clips announced before their event is stored wait, up to this many. */
#define MAX_PENDING_CLIPS 256
/* Events kept in memory while the diary cannot be written. */
#define MAX_UNSAVED_EVENTS 1000
/* How often the writer tries again while the diary fails, ms. */
#define RETRY_INTERVAL_MS 1000

enum {
  PROP_0,
  PROP_LOCATION,
  PROP_SAMPLE_INTERVAL,
  PROP_SAMPLE_DISTANCE,
  PROP_COMMIT_INTERVAL,
  PROP_MAX_SIZE,
  PROP_DRIVE_ID,
  PROP_CLIP_FOLDER,
  PROP_PRE_ROLL,
  PROP_POST_ROLL,
  PROP_VEHICLE,
  PROP_DRIVER,
  PROP_DRAIN_TIMEOUT,
};

enum {
  SIGNAL_ADD_CLIP,
  LAST_SIGNAL,
};
static guint signals[LAST_SIGNAL];

namespace diary = ppd::diary;

struct TrackHistory {
  diary::Track track;
  double last_update = 0;  /* running time, s */
};

/* What the element keeps while running; `lock` guards it, since add-clip may
 * be emitted from any thread. The diary is written by `writer`'s thread
 * (lib/diary/writer.hpp): the streaming thread only hands it values, so a
 * diary that does not answer never holds a frame up. */
struct DiarySinkState {
  std::mutex lock;
  std::unique_ptr<diary::DiaryWriter> writer;  /* none: the drive is not being saved */
  bool drive_started = false;
  bool drained = false;         /* EOS waited for the writer (or gave up waiting) */
  std::string tag_uri;
  guint64 frames = 0;

  bool have_pose = false;
  double last_t = 0, last_x = 0, last_z = 0, last_speed = 0;
  bool last_valid = false;
  diary::DriveTotals totals;
  bool have_sample = false;
  double sample_t = 0, sample_odometer = 0;
  double commit_t = 0;

  std::map<guint64, TrackHistory> tracks;
  double tracks_pruned_t = 0;

  std::string location;
  gint64 max_size = 0;
  /* The drive's car and driver, as the properties were at start. */
  std::string vehicle, driver;
  double drain_timeout = DEFAULT_DRAIN_TIMEOUT;
};

/* The clip recorder behind the sink while clip-folder is set. A GstBaseSink
 * holds no elements, so the recorder's bin runs in a pipeline of its own,
 * fed through `pad`, a source pad of ours linked to the bin's sink pad.
 * Made in start(), gone after stop(); the streaming thread pushes into it,
 * the recorder's encoder thread calls clip_done() and its bus handler. */
struct ClipFeed {
  PpdClipRecorder *recorder = nullptr;
  GstElement *pipeline = nullptr;
  GstPad *pad = nullptr;
  std::string diary_folder;     /* clip paths are stored relative to it */
  bool push_failed = false;     /* warned once; no more frames go in */

  /* The recorder's pipeline posted EOS (its clips are done) or an error;
   * or the sink is unlocking (flush, stop): the EOS wait ends. */
  std::mutex lock;
  std::condition_variable cond;
  bool done = false;
  bool unlocking = false;
};

struct _GstPpdDiarySink {
  GstBaseSink parent;

  /* properties, under the object lock */
  gchar *location;
  gdouble sample_interval;
  gdouble sample_distance;
  gdouble commit_interval;
  guint64 max_size;
  gchar *clip_folder;
  gdouble pre_roll;
  gdouble post_roll;
  gchar *vehicle;
  gchar *driver;
  gdouble drain_timeout;

  DiarySinkState *state;
  /* Set and cleared under the object lock, so that a caps query from any
   * thread sees a whole one; used without it by the streaming thread. */
  ClipFeed *clips;
};

G_DEFINE_TYPE (GstPpdDiarySink, gst_ppd_diary_sink, GST_TYPE_BASE_SINK);
GST_ELEMENT_REGISTER_DEFINE (ppddiarysink, "ppddiarysink", GST_RANK_NONE,
    GST_TYPE_PPD_DIARY_SINK);

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);

static void
gst_ppd_diary_sink_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOCATION:
      g_free (self->location);
      self->location = g_value_dup_string (value);
      break;
    case PROP_SAMPLE_INTERVAL:
      self->sample_interval = g_value_get_double (value);
      break;
    case PROP_SAMPLE_DISTANCE:
      self->sample_distance = g_value_get_double (value);
      break;
    case PROP_COMMIT_INTERVAL:
      self->commit_interval = g_value_get_double (value);
      break;
    case PROP_MAX_SIZE:
      self->max_size = g_value_get_uint64 (value);
      break;
    case PROP_CLIP_FOLDER:
      g_free (self->clip_folder);
      self->clip_folder = g_value_dup_string (value);
      break;
    case PROP_PRE_ROLL:
      self->pre_roll = g_value_get_double (value);
      break;
    case PROP_POST_ROLL:
      self->post_roll = g_value_get_double (value);
      break;
    case PROP_VEHICLE:
      g_free (self->vehicle);
      self->vehicle = g_value_dup_string (value);
      break;
    case PROP_DRIVER:
      g_free (self->driver);
      self->driver = g_value_dup_string (value);
      break;
    case PROP_DRAIN_TIMEOUT:
      self->drain_timeout = g_value_get_double (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_ppd_diary_sink_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (object);

  if (prop_id == PROP_DRIVE_ID) {
    gint64 id = 0;
    if (self->state) {
      std::lock_guard < std::mutex > g (self->state->lock);
      if (self->state->writer)
        id = self->state->writer->driveId ();
    }
    g_value_set_int64 (value, id);
    return;
  }
  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_LOCATION:
      g_value_set_string (value, self->location);
      break;
    case PROP_SAMPLE_INTERVAL:
      g_value_set_double (value, self->sample_interval);
      break;
    case PROP_SAMPLE_DISTANCE:
      g_value_set_double (value, self->sample_distance);
      break;
    case PROP_COMMIT_INTERVAL:
      g_value_set_double (value, self->commit_interval);
      break;
    case PROP_MAX_SIZE:
      g_value_set_uint64 (value, self->max_size);
      break;
    case PROP_CLIP_FOLDER:
      g_value_set_string (value, self->clip_folder);
      break;
    case PROP_PRE_ROLL:
      g_value_set_double (value, self->pre_roll);
      break;
    case PROP_POST_ROLL:
      g_value_set_double (value, self->post_roll);
      break;
    case PROP_VEHICLE:
      g_value_set_string (value, self->vehicle);
      break;
    case PROP_DRIVER:
      g_value_set_string (value, self->driver);
      break;
    case PROP_DRAIN_TIMEOUT:
      g_value_set_double (value, self->drain_timeout);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

/* A storage failure: a warning on the bus. The writer tells one per run of
 * failures (a full disk would otherwise post one per frame), never an
 * error: what is not written now is kept in memory and retried (bounded:
 * MAX_UNSAVED_EVENTS events, Diary::kMaxPendingSamples samples). */
static void
storage_failed (GstPpdDiarySink * self, diary::DiaryError::Kind kind, const char *what,
    const char *doing)
{
  const char *file = self->state->location.c_str ();
  switch (kind) {
    case diary::DiaryError::Kind::Full:
      GST_ELEMENT_WARNING (self, RESOURCE, NO_SPACE_LEFT,
          ("No space left on device for the diary \"%s\": %s is not saved yet "
              "(kept and retried while the drive goes on).", file, doing), ("%s", what));
      break;
    case diary::DiaryError::Kind::Busy:
      GST_ELEMENT_WARNING (self, RESOURCE, BUSY,
          ("The diary \"%s\" has been locked by another program for more than %d s: "
              "%s is not saved yet (kept and retried).", file,
              diary::Diary::kBusyTimeoutMs / 1000, doing), ("%s", what));
      break;
    case diary::DiaryError::Kind::ReadOnly:
    case diary::DiaryError::Kind::CannotOpen:
      GST_ELEMENT_WARNING (self, RESOURCE, OPEN_WRITE,
          ("Cannot write the diary \"%s\": %s is not being saved.", file, doing),
          ("%s", what));
      break;
    case diary::DiaryError::Kind::Corrupt:
    case diary::DiaryError::Kind::NewerSchema:
      GST_ELEMENT_WARNING (self, RESOURCE, OPEN_READ_WRITE,
          ("The diary file \"%s\" is not usable: %s is not being saved.", file, doing),
          ("%s", what));
      break;
    default:
      GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
          ("Writing the diary \"%s\" failed: %s is not saved yet (kept and retried).", file,
              doing), ("%s", what));
      break;
  }
}

/* From the writer's thread (or, for a bound hit, the streaming thread). */
static void
writer_notice (GstPpdDiarySink * self, const diary::WriterNotice & n)
{
  switch (n.what) {
    case diary::WriterNotice::What::Failed:
      if (n.fatal && (n.kind == diary::DiaryError::Kind::Corrupt
              || n.kind == diary::DiaryError::Kind::NewerSchema)) {
        /* Opened late, and not a diary after all: as at start. */
        GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE,
            ("Cannot record into the diary \"%s\": %s.", self->state->location.c_str (),
                n.message.c_str ()), ("the file was not changed"));
        break;
      }
      storage_failed (self, n.kind, n.message.c_str (), n.doing.c_str ());
      break;
    case diary::WriterNotice::What::Recovered:
      GST_INFO_OBJECT (self, "the diary takes writes again");
      break;
    case diary::WriterNotice::What::Dropped:
      if (n.kind == diary::DiaryError::Kind::Other && !n.message.empty ())
        GST_WARNING_OBJECT (self, "%s dropped: %s", n.doing.c_str (), n.message.c_str ());
      else
        GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
            ("The diary \"%s\" has not taken writes for too long: %zu of the oldest rows "
                "waiting for it (%s) were dropped.", self->state->location.c_str (), n.count,
                n.doing.c_str ()), (NULL));
      break;
  }
}

/* ---- event clips: a PpdClipRecorder fed with the frames the sink gets ---- */

static gboolean add_clip_locked (GstPpdDiarySink * self, guint64 event_id,
    const gchar * location, guint64 stream_start, guint64 stream_end);

/* The path a clip is stored under: relative to the diary's folder when the
 * clip is inside it, so that the diary and its clips move together and the
 * viewer serves them from there; absolute otherwise. */
static std::string
stored_clip_path (const ClipFeed * feed, const gchar * path)
{
  gchar *canonical = g_canonicalize_filename (path, NULL);
  std::string p = canonical;
  g_free (canonical);
  std::string base = feed->diary_folder;
  if (base.empty () || base.back () != G_DIR_SEPARATOR)
    base += G_DIR_SEPARATOR;
  if (p.size () > base.size () && p.compare (0, base.size (), base) == 0)
    return p.substr (base.size ());
  return p;
}

/* From the recorder's encoder thread (or the one stopping the sink), outside
 * the recorder's lock: the clip goes into the diary for each of its events.
 * A rewritten clip (`replaces`) has the same path, which the diary updates
 * per event rather than adding a second row. */
static void
clip_done (const PpdClipInfo * clip, gpointer user_data)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (user_data);
  GString *ids = g_string_new (NULL);
  for (guint i = 0; i < clip->n_events; i++)
    g_string_append_printf (ids, "%s%" G_GUINT64_FORMAT, i ? ", " : "", clip->event_ids[i]);
  if (clip->error) {
    /* The partial file is gone: a full disk keeps its space for the diary. */
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
        ("Could not write the clip \"%s\" of events %s: %s.", clip->path ? clip->path : "(no file)",
            ids->str, clip->error->message), (NULL));
    g_string_free (ids, TRUE);
    return;
  }
  /* The state outlives the recorder: stop() ends the recorder first. */
  DiarySinkState *st = self->state;
  const std::string path = stored_clip_path (self->clips, clip->path);
  GST_INFO_OBJECT (self, "clip %s of events %s%s", path.c_str (), ids->str,
      clip->replaces ? " (rewritten)" : "");
  g_string_free (ids, TRUE);
  std::lock_guard < std::mutex > g (st->lock);
  for (guint i = 0; i < clip->n_events; i++)
    add_clip_locked (self, clip->event_ids[i], path.c_str (), clip->start_stream_time,
        clip->end_stream_time);
}

static void
clips_end_wait (ClipFeed * feed)
{
  std::lock_guard < std::mutex > g (feed->lock);
  feed->done = true;
  feed->cond.notify_all ();
}

/* The recorder's pipeline has no one reading its bus: every message is
 * handled here, in the thread posting it, and dropped, so none pile up
 * over a long drive. */
static GstBusSyncReply
recorder_bus_message (GstBus * bus, GstMessage * m, gpointer user_data)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (user_data);
  ClipFeed *feed = self->clips;
  if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gchar *dbg = NULL;
    gst_message_parse_error (m, &err, &dbg);
    GST_ELEMENT_WARNING (self, STREAM, FAILED,
        ("The event clip recorder failed: %s", err->message), ("%s", dbg ? dbg : ""));
    g_clear_error (&err);
    g_free (dbg);
    if (feed)
      clips_end_wait (feed);
  } else if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS && feed) {
    clips_end_wait (feed);
  }
  /* A sync handler that drops a message owns it (and the message holds the
   * recorder's elements: without this the whole recorder bin leaked). */
  gst_message_unref (m);
  return GST_BUS_DROP;
}

/* The recorder does not take our frames: the diary goes on without clips. */
static void
clips_failed (GstPpdDiarySink * self, const char *why)
{
  self->clips->push_failed = true;
  GST_ELEMENT_WARNING (self, STREAM, FAILED,
      ("Event clips are not being recorded: %s.", why), (NULL));
}

static void
clips_start (GstPpdDiarySink * self, const std::string & location)
{
  PpdClipRecorderSettings settings;
  ppd_clip_recorder_settings_init (&settings);
  GST_OBJECT_LOCK (self);
  const std::string folder = self->clip_folder ? self->clip_folder : "";
  settings.pre_roll = self->pre_roll;
  settings.post_roll = self->post_roll;
  GST_OBJECT_UNLOCK (self);
  if (folder.empty ())
    return;

  /* Said at start, when the user can still do something; each lost clip
   * is a warning of its own later. */
  if (g_mkdir_with_parents (folder.c_str (), 0755) != 0 || g_access (folder.c_str (), W_OK) != 0) {
    const int err = errno;
    GST_ELEMENT_WARNING (self, RESOURCE, OPEN_WRITE,
        ("Cannot write clips into \"%s\": event clips will be lost.", folder.c_str ()),
        ("%s", g_strerror (err)));
  }
  /* One folder may take the clips of many drives, as one diary does. */
  GDateTime *now = g_date_time_new_now_local ();
  gchar *prefix = g_date_time_format (now, "drive-%Y%m%d-%H%M%S-");
  g_date_time_unref (now);
  settings.folder = folder.c_str ();
  settings.file_prefix = prefix;

  auto *feed = new ClipFeed ();
  gchar *diary_path = g_canonicalize_filename (location.empty ()? "." : location.c_str (), NULL);
  gchar *diary_folder = g_path_get_dirname (diary_path);
  feed->diary_folder = diary_folder;
  g_free (diary_folder);
  g_free (diary_path);
  feed->recorder = ppd_clip_recorder_new (&settings, clip_done, self);
  g_free (prefix);
  if (!feed->recorder) {
    GST_ELEMENT_WARNING (self, CORE, MISSING_PLUGIN,
        ("Event clips are not being recorded: they need videoconvert, videoscale, vp8enc, "
            "appsink, appsrc, webmmux and filesink (gst-plugins-base and -good)."), (NULL));
    delete feed;
    return;
  }
  feed->pipeline = gst_pipeline_new (NULL);
  GstElement *bin = ppd_clip_recorder_get_bin (feed->recorder);
  gst_bin_add (GST_BIN (feed->pipeline), bin);
  feed->pad = gst_pad_new ("clips", GST_PAD_SRC);
  GstPad *bin_sink = gst_element_get_static_pad (bin, "sink");
  gst_pad_link (feed->pad, bin_sink);
  gst_object_unref (bin_sink);
  gst_pad_set_active (feed->pad, TRUE);
  GstBus *bus = gst_element_get_bus (feed->pipeline);
  gst_bus_set_sync_handler (bus, recorder_bus_message, self, NULL);
  gst_object_unref (bus);

  GST_OBJECT_LOCK (self);
  self->clips = feed;
  GST_OBJECT_UNLOCK (self);
  /* ASYNC until the first frame prerolls the recorder's appsink. */
  if (gst_element_set_state (feed->pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
    clips_failed (self, "the recorder does not start");
  GST_INFO_OBJECT (self, "clips into %s, stored relative to %s", folder.c_str (),
      feed->diary_folder.c_str ());
}

static void
clips_stop (GstPpdDiarySink * self)
{
  ClipFeed *feed = self->clips;
  if (!feed)
    return;
  gst_element_set_state (feed->pipeline, GST_STATE_NULL);
  /* Stopped before the recorder saw EOS: the clips it holds are finished
   * with what there is, so that they play, and stored. */
  ppd_clip_recorder_finish (feed->recorder);
  ppd_clip_recorder_free (feed->recorder);
  GstBus *bus = gst_element_get_bus (feed->pipeline);
  gst_bus_set_sync_handler (bus, NULL, NULL, NULL);
  gst_object_unref (bus);
  gst_pad_set_active (feed->pad, FALSE);
  GstPad *peer = gst_pad_get_peer (feed->pad);
  if (peer) {
    gst_pad_unlink (feed->pad, peer);
    gst_object_unref (peer);
  }
  GST_OBJECT_LOCK (self);
  self->clips = NULL;
  GST_OBJECT_UNLOCK (self);
  gst_object_unref (feed->pad);
  gst_object_unref (feed->pipeline);
  delete feed;
}

/* A frame for the recorder, from the streaming thread. */
static void
clips_push (GstPpdDiarySink * self, GstBuffer * buf)
{
  ClipFeed *feed = self->clips;
  if (!feed || feed->push_failed)
    return;
  const GstFlowReturn ret = gst_pad_push (feed->pad, gst_buffer_ref (buf));
  if (ret != GST_FLOW_OK && ret != GST_FLOW_FLUSHING)
    clips_failed (self, gst_flow_get_name (ret));
}

/* The events that make the recorder's stream: its start, format, segment,
 * flushes and end. At EOS the sink waits until the recorder's pipeline
 * posts EOS: by then every clip is written and stored, before the
 * application hears of the end. */
static void
clips_forward_event (GstPpdDiarySink * self, GstEvent * event)
{
  ClipFeed *feed = self->clips;
  if (!feed)
    return;
  const GstEventType type = GST_EVENT_TYPE (event);
  if (type != GST_EVENT_STREAM_START && type != GST_EVENT_CAPS && type != GST_EVENT_SEGMENT
      && type != GST_EVENT_FLUSH_START && type != GST_EVENT_FLUSH_STOP && type != GST_EVENT_EOS)
    return;
  if (type == GST_EVENT_FLUSH_STOP) {
    std::lock_guard < std::mutex > g (feed->lock);
    feed->done = false;
  }
  if (feed->push_failed)
    return;
  const gboolean pushed = gst_pad_push_event (feed->pad, gst_event_ref (event));
  if (!pushed && type == GST_EVENT_CAPS) {
    clips_failed (self, "the recorder does not take the video's format");
    return;
  }
  if (type != GST_EVENT_EOS || !pushed)
    return;
  std::unique_lock < std::mutex > g (feed->lock);
  if (!feed->cond.wait_for (g, std::chrono::seconds (CLIP_EOS_TIMEOUT_S),
          [feed] { return feed->done || feed->unlocking; }))
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
        ("The event clips were not finished within %d s of the end of the drive.",
            CLIP_EOS_TIMEOUT_S), (NULL));
}

/* A flush or a state change away from PAUSED must not wait on clips. */
static gboolean
gst_ppd_diary_sink_unlock (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  ClipFeed *feed = self->clips;
  if (feed) {
    std::lock_guard < std::mutex > g (feed->lock);
    feed->unlocking = true;
    feed->cond.notify_all ();
  }
  if (self->state && self->state->writer)
    self->state->writer->interrupt ();
  return TRUE;
}

static gboolean
gst_ppd_diary_sink_unlock_stop (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  ClipFeed *feed = self->clips;
  if (feed) {
    std::lock_guard < std::mutex > g (feed->lock);
    feed->unlocking = false;
  }
  if (self->state && self->state->writer)
    self->state->writer->resume ();
  return TRUE;
}

/* Any caps without clips; with them, what the recorder takes (raw video). */
static GstCaps *
gst_ppd_diary_sink_get_caps (GstBaseSink * sink, GstCaps * filter)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  GST_OBJECT_LOCK (self);
  const bool want_clips = self->clip_folder && *self->clip_folder;
  GstPad *feed_pad = self->clips ? GST_PAD (gst_object_ref (self->clips->pad)) : NULL;
  GST_OBJECT_UNLOCK (self);
  if (feed_pad) {
    GstCaps *caps = gst_pad_peer_query_caps (feed_pad, filter);
    gst_object_unref (feed_pad);
    return caps;
  }
  GstCaps *caps = want_clips ? gst_caps_new_empty_simple ("video/x-raw") : gst_caps_new_any ();
  if (filter) {
    GstCaps *both = gst_caps_intersect_full (filter, caps, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (caps);
    caps = both;
  }
  return caps;
}

/* Opens the diary at st->location and starts its writer. FALSE only for a
 * file that is not a usable diary (an error is posted); any other failure
 * is a warning, and the writer opens it later when it may yet succeed. */
static gboolean
open_diary (GstPpdDiarySink * self)
{
  DiarySinkState *st = self->state;
  const char *location = st->location.c_str ();
  std::unique_ptr < diary::Diary > opened;
  diary::WriterOptions options;
  options.max_events = MAX_UNSAVED_EVENTS;
  options.max_clips = MAX_PENDING_CLIPS;
  options.retry_interval = std::chrono::milliseconds (RETRY_INTERVAL_MS);
  try {
    opened = std::make_unique < diary::Diary > (st->location,
        diary::Diary::Mode::ReadWrite, st->max_size);
    GST_INFO_OBJECT (self, "diary %s, schema %d", location, diary::Diary::kSchemaVersion);
  } catch (const diary::DiaryError & e) {
    switch (e.kind ()) {
      case diary::DiaryError::Kind::Corrupt:
      case diary::DiaryError::Kind::NewerSchema:
        /* The file is someone else's, damaged or newer: nothing of this
         * drive could ever go into it, and it was left as it was. An error
         * now, while the user can still point at the right file. */
        GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE,
            ("Cannot record into the diary \"%s\": %s.", location, e.what ()),
            ("the file was not changed"));
        return FALSE;
      case diary::DiaryError::Kind::ReadOnly:
      case diary::DiaryError::Kind::CannotOpen:
        /* A location that cannot be written: the video goes on and the
         * clips are still recorded; the diary is lost for this run, and
         * said so. */
        storage_failed (self, e.kind (), e.what (), "the drive");
        return TRUE;
      default:
        /* A lock held too long, a full disk, a server down: the writer
         * opens it again at each retry. */
        storage_failed (self, e.kind (), e.what (), "the drive");
        options.failing = true;
        break;
    }
  }
  st->writer = std::make_unique < diary::DiaryWriter > (std::move (opened), st->location,
      st->max_size,[self](const diary::WriterNotice & n) { writer_notice (self, n); }, options);
  return TRUE;
}

static gboolean
gst_ppd_diary_sink_start (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);

  GST_OBJECT_LOCK (self);
  std::string location = self->location ? self->location : "";
  const gint64 max_size = (gint64) MIN (self->max_size, (guint64) G_MAXINT64);
  const std::string vehicle = ppd_vehicle_name (self->vehicle);
  const std::string driver = self->driver ? self->driver : "";
  const double drain_timeout = self->drain_timeout;
  GST_OBJECT_UNLOCK (self);

  auto *st = new DiarySinkState ();
  delete self->state;
  self->state = st;
  st->location = location;
  st->vehicle = vehicle;
  st->driver = driver;
  st->drain_timeout = drain_timeout;
  if (location.empty ()) {
    GST_ELEMENT_WARNING (self, RESOURCE, NOT_FOUND,
        ("No diary location set: the drive is not being saved."), (NULL));
    clips_start (self, location);
    return TRUE;
  }
  st->max_size = max_size;
  if (!open_diary (self)) {
    delete st;
    self->state = NULL;
    return FALSE;
  }
  clips_start (self, location);
  return TRUE;
}

static std::chrono::milliseconds
drain_ms (double seconds)
{
  return std::chrono::milliseconds ((gint64) (seconds * 1000));
}

/* The end of the drive into the writer's queue: the totals as of the last
 * frame (samples store them only every sample-interval, and a drive's last
 * half second was missing from its distance: KITTI 00, 3 % short) and a
 * commit. Under st->lock. */
static void
queue_drive_end (DiarySinkState * st)
{
  if (st->have_pose)
    st->writer->setTotals (st->totals);
  st->writer->commit ();
}

static gboolean
gst_ppd_diary_sink_stop (GstBaseSink * sink)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;
  if (!st)
    return TRUE;
  /* First, while the writer runs: the recorder stores the clips that
   * stopping finishes. */
  clips_stop (self);
  diary::DiaryWriter *writer = st->writer.get ();
  if (writer) {
    {
      std::lock_guard < std::mutex > g (st->lock);
      if (st->drive_started)
        queue_drive_end (st);
    }
    /* Stopped without EOS (or EOS gave up waiting): one more wait, then
     * what the diary has not taken is lost, and said so. */
    writer->finish (drain_ms (st->drained ? 0 : st->drain_timeout));
    const diary::WriterCounts c = writer->counts ();
    if (c.events_waiting + c.events_dropped > 0)
      GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
          ("%zu events of the drive could not be saved in the diary \"%s\".",
              (size_t) (c.events_waiting + c.events_dropped), st->location.c_str ()), (NULL));
    if (c.events_late > 0)
      GST_INFO_OBJECT (self, "%" G_GUINT64_FORMAT " events were stored by a retry",
          (guint64) c.events_late);
    if (c.samples_waiting + c.samples_dropped > 0)
      GST_WARNING_OBJECT (self, "%zu trajectory samples not stored",
          (size_t) (c.samples_waiting + c.samples_dropped));
    if (c.clips_waiting + c.clips_dropped > 0)
      GST_WARNING_OBJECT (self, "%zu clips of events never stored were dropped",
          (size_t) (c.clips_waiting + c.clips_dropped));
  }
  delete st;
  self->state = NULL;
  return TRUE;
}

/* Running time of a buffer, in seconds; frames without timestamps count as
 * 30 per second, as in ppdevents. */
static double
running_seconds (GstBaseSink * sink, GstBuffer * buf, guint64 frame, GstClockTime * rt_out)
{
  const GstClockTime pts = GST_BUFFER_PTS (buf);
  GstClockTime rt = GST_CLOCK_TIME_IS_VALID (pts) && sink->segment.format == GST_FORMAT_TIME ?
      gst_segment_to_running_time (&sink->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  *rt_out = rt;
  return GST_CLOCK_TIME_IS_VALID (rt) ? (double) rt / GST_SECOND : frame / 30.0;
}

/* The source's URI: asked upstream, else a location tag seen earlier. */
static std::string
source_uri (GstPpdDiarySink * self)
{
  std::string uri;
  GstQuery *q = gst_query_new_uri ();
  if (gst_pad_peer_query (GST_BASE_SINK_PAD (self), q)) {
    gchar *u = NULL;
    gst_query_parse_uri (q, &u);
    if (u)
      uri = u;
    g_free (u);
  }
  gst_query_unref (q);
  return uri.empty ()? self->state->tag_uri : uri;
}

/* The caps as the drive's camera settings, a JSON object. */
static std::string
camera_json (GstPpdDiarySink * self)
{
  GstCaps *caps = gst_pad_get_current_caps (GST_BASE_SINK_PAD (self));
  std::string json = "{}";
  if (caps && gst_caps_get_size (caps) > 0) {
    const GstStructure *s = gst_caps_get_structure (caps, 0);
    gint w = 0, h = 0, fn = 0, fd = 1;
    gst_structure_get_int (s, "width", &w);
    gst_structure_get_int (s, "height", &h);
    gst_structure_get_fraction (s, "framerate", &fn, &fd);
    gchar *text = gst_caps_to_string (caps);
    /* The caps string goes through a JSON string escape: it is ours to quote. */
    std::string escaped;
    for (const char *c = text; *c; c++) {
      if (*c == '"' || *c == '\\')
        escaped += '\\';
      if ((unsigned char) *c >= 0x20)
        escaped += *c;
    }
    g_free (text);
    gchar *j = g_strdup_printf ("{\"width\":%d,\"height\":%d,\"framerate\":%.6g,\"caps\":\"%s\"}",
        w, h, fd ? (double) fn / fd : 0.0, escaped.c_str ());
    json = j;
    g_free (j);
  }
  if (caps)
    gst_caps_unref (caps);
  return json;
}

/* Unix time in ns of the buffer's reference timestamp, or -1. */
static gint64
reference_wall_ns (GstBuffer * buf)
{
  gpointer iter = NULL;
  GstMeta *m;
  while ((m = gst_buffer_iterate_meta_filtered (buf, &iter,
              GST_REFERENCE_TIMESTAMP_META_API_TYPE))) {
    GstReferenceTimestampMeta *r = (GstReferenceTimestampMeta *) m;
    const GstStructure *s = r->reference ? gst_caps_get_structure (r->reference, 0) : NULL;
    if (!s)
      continue;
    if (gst_structure_has_name (s, "timestamp/x-unix"))
      return (gint64) r->timestamp;
    /* NTP counts from 1900. */
    if (gst_structure_has_name (s, "timestamp/x-ntp"))
      return (gint64) r->timestamp - (gint64) G_GUINT64_CONSTANT (2208988800) * GST_SECOND;
  }
  return -1;
}

static void
start_drive (GstPpdDiarySink * self, GstBuffer * buf, GstClockTime rt)
{
  DiarySinkState *st = self->state;
  st->drive_started = true;
  diary::DriveInfo info;
  const gint64 rt_ns = GST_CLOCK_TIME_IS_VALID (rt) ? (gint64) rt : 0;
  const gint64 ref = reference_wall_ns (buf);
  if (ref >= 0) {
    info.start_wall_ns = ref - rt_ns;
    info.wall_clock = "reference";
  } else {
    info.start_wall_ns = g_get_real_time () * 1000 - rt_ns;
    info.wall_clock = "system";
  }
  info.source_uri = source_uri (self);
  info.camera_json = camera_json (self);
  info.vehicle = st->vehicle;
  if (!st->driver.empty ())
    info.driver = st->driver;
  GST_INFO_OBJECT (self, "drive of %s from %s (%s clock)", st->vehicle.c_str (),
      info.source_uri.c_str (), info.wall_clock.c_str ());
  if (st->writer)
    st->writer->beginDrive (info);
}

static const char *
class_name (PpdObjectClass c)
{
  switch (c) {
    case PPD_OBJECT_CLASS_PEDESTRIAN:
      return "pedestrian";
    case PPD_OBJECT_CLASS_VEHICLE:
      return "vehicle";
    case PPD_OBJECT_CLASS_CYCLIST:
      return "cyclist";
    default:
      return "none";
  }
}

static const char *
vehicle_name (PpdVehicleType v)
{
  switch (v) {
    case PPD_VEHICLE_TYPE_CAR:
      return "car";
    case PPD_VEHICLE_TYPE_BUS:
      return "bus";
    case PPD_VEHICLE_TYPE_TRUCK:
      return "truck";
    default:
      return "none";
  }
}

static gint64
to_ns (GstClockTime t)
{
  return GST_CLOCK_TIME_IS_VALID (t) ? (gint64) t : diary::kNoTime;
}

/* An event of the metas, or of ppdevents' `ppd-event` structure as the
 * metadata library reads it, as the diary stores it. */
static diary::Event
diary_event (const PpdEvent & p)
{
  diary::Event e;
  e.event_id = p.id;
  e.type = ppd_event_get_event_type_name (&p) ? ppd_event_get_event_type_name (&p) : "";
  e.complete = p.complete;
  e.start_running_ns = to_ns (p.start_running_time);
  e.end_running_ns = to_ns (p.end_running_time);
  e.start_stream_ns = to_ns (p.start_stream_time);
  e.end_stream_ns = to_ns (p.end_stream_time);
  e.confidence = p.confidence;
  e.cause = class_name (p.cause);
  e.mean_speed = p.mean_speed;
  e.distance = p.distance;
  e.start_x = p.start_x;
  e.start_z = p.start_z;
  e.end_x = p.end_x;
  e.end_z = p.end_z;
  e.stop_distance = p.stop_distance;
  e.peak_deceleration = p.peak_deceleration;
  for (guint a = 0; a < p.n_actors && a < PPD_EVENT_MAX_ACTORS; a++)
    e.actors.push_back (p.actors[a]);
  return e;
}

/* An event, inserted or updated by its id, with where its actors went. */
static void
store_event (GstPpdDiarySink * self, const diary::Event & e)
{
  DiarySinkState *st = self->state;
  if (!st->writer || !st->drive_started)
    return;
  std::vector < diary::Track > actors;
  for (uint64_t a:e.actors) {
    auto it = st->tracks.find (a);
    if (it != st->tracks.end ())
      actors.push_back (it->second.track);
  }
  GST_DEBUG_OBJECT (self, "event %" G_GUINT64_FORMAT " %s to the diary", (guint64) e.event_id,
      e.type.c_str ());
  st->writer->putEvent (e, std::move (actors));
}

/* A `ppd-gap` (ppdsrc rebuilt its source): stored, and the time without
 * video is not counted as driving or standing. */
static void
store_gap (GstPpdDiarySink * self, const GstStructure * s)
{
  DiarySinkState *st = self->state;
  st->have_pose = false;
  if (!st->writer || !st->drive_started)
    return;
  diary::Gap g;
  guint64 lost = GST_CLOCK_TIME_NONE, resumed = GST_CLOCK_TIME_NONE;
  gst_structure_get_uint64 (s, "lost", &lost);
  gst_structure_get_uint64 (s, "resumed", &resumed);
  if (!GST_CLOCK_TIME_IS_VALID (lost) || !GST_CLOCK_TIME_IS_VALID (resumed) || resumed < lost) {
    GST_WARNING_OBJECT (self, "a ppd-gap without its times: not stored");
    return;
  }
  g.start_running_ns = (gint64) lost;
  g.end_running_ns = (gint64) resumed;
  if (const gchar * reason = gst_structure_get_string (s, "reason"))
    g.reason = reason;
  GST_INFO_OBJECT (self, "gap of %.1f s", g.seconds ());
  st->writer->addGap (g);
}

static void
update_totals (GstPpdDiarySink * self, const PpdEgoMotionMeta * ego, double t)
{
  DiarySinkState *st = self->state;
  if (st->have_pose && t > st->last_t) {
    /* The interval since the last frame is the last frame's: driving or stopped. */
    const double dt = t - st->last_t;
    st->totals.duration += dt;
    /* A frame with no measurement (the stream's first) is not a stop. */
    if (st->last_valid && std::fabs (st->last_speed) < DEFAULT_STOPPED_SPEED)
      st->totals.stopped += dt;
    st->totals.distance += std::hypot (ego->x - st->last_x, ego->z - st->last_z);
  }
  st->have_pose = true;
  st->last_t = t;
  st->last_x = ego->x;
  st->last_z = ego->z;
  st->last_speed = ego->speed;
  st->last_valid = ego->valid;
}

static void
update_tracks (GstPpdDiarySink * self, PpdTracksMeta * tm, double t)
{
  DiarySinkState *st = self->state;
  for (guint i = 0; tm && i < tm->n_tracks; i++) {
    const PpdTrack & p = tm->tracks[i];
    if (p.state == PPD_TRACK_STATE_TENTATIVE)
      continue;
    TrackHistory & h = st->tracks[p.id];
    diary::Track & tr = h.track;
    tr.track_id = p.id;
    tr.object_class = class_name (p.object_class);
    tr.vehicle_type = vehicle_name (p.vehicle_type);
    if (tr.first_seen_ns == diary::kNoTime)
      tr.first_seen_ns = to_ns (p.first_seen);
    tr.last_seen_ns = to_ns (p.last_seen);
    h.last_update = t;
    if ((tr.samples.empty () || t - tr.samples.back ().t >= TRACK_SAMPLE_S)
        && std::isfinite (p.world_x) && std::isfinite (p.world_z)) {
      tr.samples.push_back ({t, p.world_x, p.world_z});
      while (!tr.samples.empty () && t - tr.samples.front ().t > TRACK_HISTORY_S)
        tr.samples.erase (tr.samples.begin ());
    }
  }
  /* Once a second: forget tracks gone for longer than any event looks back. */
  if (t - st->tracks_pruned_t >= 1.0) {
    st->tracks_pruned_t = t;
    for (auto it = st->tracks.begin (); it != st->tracks.end ();)
      it = t - it->second.last_update > TRACK_HISTORY_S ? st->tracks.erase (it) : std::next (it);
  }
}

static GstFlowReturn
gst_ppd_diary_sink_render (GstBaseSink * sink, GstBuffer * buf)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;

  GST_OBJECT_LOCK (self);
  const double sample_interval = self->sample_interval;
  const double sample_distance = self->sample_distance;
  const double commit_interval = self->commit_interval;
  GST_OBJECT_UNLOCK (self);

  /* The lock is let go before the frame goes on to the clip recorder: its
   * queue may block the push, and its thread takes the lock to store clips. */
  std::unique_lock < std::mutex > g (st->lock);
  GstClockTime rt;
  const double t = running_seconds (sink, buf, st->frames++, &rt);
  if (!st->drive_started)
    start_drive (self, buf, rt);

  if (PpdEgoMotionMeta * ego = ppd_buffer_get_ego_motion_meta (buf)) {
    update_totals (self, ego, t);
    if (!st->have_sample || t - st->sample_t >= sample_interval
        || st->totals.distance - st->sample_odometer >= sample_distance) {
      st->have_sample = true;
      st->sample_t = t;
      st->sample_odometer = st->totals.distance;
      diary::TrajectorySample s;
      s.t = t;
      s.x = ego->x;
      s.z = ego->z;
      s.yaw = ego->yaw;
      s.speed = ego->speed;
      s.odometer = st->totals.distance;
      s.stopped = st->totals.stopped;
      if (st->writer) {
        st->writer->addSample (s);
        st->writer->setTotals (st->totals);
      }
    }
  }
  update_tracks (self, ppd_buffer_get_tracks_meta (buf), t);

  if (PpdEventMeta * em = ppd_buffer_get_event_meta (buf)) {
    for (guint i = 0; i < em->n_events; i++) {
      const PpdEvent & p = em->events[i];
      store_event (self, diary_event (p));
      if (self->clips)
        ppd_clip_recorder_request (self->clips->recorder, p.id, p.start_running_time,
            p.end_running_time, p.complete);
    }
  }

  if (st->drive_started && st->writer && t - st->commit_t >= commit_interval) {
    st->commit_t = t;
    st->writer->commit ();
  }
  g.unlock ();
  clips_push (self, buf);
  return GST_FLOW_OK;
}

static gboolean
add_clip_locked (GstPpdDiarySink * self, guint64 event_id, const gchar * location,
    guint64 stream_start, guint64 stream_end)
{
  DiarySinkState *st = self->state;
  if (!location || !*location)
    return FALSE;
  diary::Clip c;
  c.path = location;
  c.start_stream_ns = to_ns (stream_start);
  c.end_stream_ns = to_ns (stream_end);
  if (st->writer)
    st->writer->addClip (event_id, c);
  return TRUE;
}

static gboolean
gst_ppd_diary_sink_add_clip (GstPpdDiarySink * self, guint64 event_id,
    const gchar * location, guint64 stream_start, guint64 stream_end)
{
  DiarySinkState *st = self->state;
  if (!st) {
    GST_WARNING_OBJECT (self, "add-clip while not running: ignored");
    return FALSE;
  }
  std::lock_guard < std::mutex > g (st->lock);
  return add_clip_locked (self, event_id, location, stream_start, stream_end);
}

static gboolean
gst_ppd_diary_sink_event (GstBaseSink * sink, GstEvent * event)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (sink);
  DiarySinkState *st = self->state;
  const GstStructure *s = gst_event_get_structure (event);

  /* Outside the diary's lock: at EOS this waits for the recorder, whose
   * thread stores the clips it finishes. */
  clips_forward_event (self, event);
  diary::DiaryWriter *eos_writer = NULL;
  if (st) {
    std::lock_guard < std::mutex > g (st->lock);
    if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM && s
        && gst_structure_has_name (s, "ppd-event")) {
      PpdEvent p;
      if (ppd_event_from_structure (s, &p)) {
        const diary::Event e = diary_event (p);
        store_event (self, e);
        /* Events still going on at EOS come this way, just before it. */
        if (self->clips)
          ppd_clip_recorder_request (self->clips->recorder, e.event_id,
              (GstClockTime) e.start_running_ns, (GstClockTime) e.end_running_ns, e.complete);
      }
    } else if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM && s
        && gst_structure_has_name (s, "ppd-clip")) {
      guint64 id = 0, start = GST_CLOCK_TIME_NONE, end = GST_CLOCK_TIME_NONE;
      gst_structure_get_uint64 (s, "event-id", &id);
      gst_structure_get_uint64 (s, "stream-start", &start);
      gst_structure_get_uint64 (s, "stream-end", &end);
      add_clip_locked (self, id, gst_structure_get_string (s, "location"), start, end);
    } else if (ppd_gap_event_parse (event, NULL, NULL)) {
      store_gap (self, s);
    } else if (GST_EVENT_TYPE (event) == GST_EVENT_TAG && st->tag_uri.empty ()) {
      GstTagList *tags = NULL;
      gchar *loc = NULL;
      gst_event_parse_tag (event, &tags);
      if (tags && gst_tag_list_get_string (tags, GST_TAG_LOCATION, &loc) && loc)
        st->tag_uri = loc;
      g_free (loc);
    } else if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && st->writer) {
      queue_drive_end (st);
      eos_writer = st->writer.get ();
    }
  }
  /* The application hears of the end once the drive is in the diary (or
   * the diary has not answered for drain-timeout); outside the lock, so
   * that the recorder's thread can still hand over clips. */
  if (eos_writer) {
    const gint64 waited = g_get_monotonic_time ();
    const bool all = eos_writer->drain (drain_ms (st->drain_timeout));
    st->drained = true;
    if (!all) {
      const diary::WriterCounts c = eos_writer->counts ();
      GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
          ("The diary \"%s\" has not taken the end of the drive within %.0f s: %zu events and "
              "%zu trajectory samples still wait (tried until the sink stops).",
              st->location.c_str (), st->drain_timeout, c.events_waiting, c.samples_waiting), (NULL));
    }
    GST_DEBUG_OBJECT (self, "the diary took the drive's end in %.3f s",
        (g_get_monotonic_time () - waited) / 1e6);
  }
  return GST_BASE_SINK_CLASS (gst_ppd_diary_sink_parent_class)->event (sink, event);
}

static void
gst_ppd_diary_sink_finalize (GObject * object)
{
  GstPpdDiarySink *self = GST_PPD_DIARY_SINK (object);
  g_free (self->location);
  g_free (self->clip_folder);
  g_free (self->vehicle);
  g_free (self->driver);
  delete self->state;
  G_OBJECT_CLASS (gst_ppd_diary_sink_parent_class)->finalize (object);
}

static void
gst_ppd_diary_sink_class_init (GstPpdDiarySinkClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSinkClass *sink_class = GST_BASE_SINK_CLASS (klass);
  const GParamFlags rw = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);

  gobject_class->set_property = gst_ppd_diary_sink_set_property;
  gobject_class->get_property = gst_ppd_diary_sink_get_property;
  gobject_class->finalize = gst_ppd_diary_sink_finalize;

  /**
   * GstPpdDiarySink:location:
   *
   * The diary: an SQLite file (created when missing), or a libpq URI
   * (`postgresql://...`) of a fleet's PostgreSQL database (docs/fleet.md).
   * Each run adds a drive.
   */
  g_object_class_install_property (gobject_class, PROP_LOCATION,
      g_param_spec_string ("location", "Location",
          "SQLite diary file (created when missing) or postgresql:// URI to add the drive to",
          DEFAULT_LOCATION, rw));
  /**
   * GstPpdDiarySink:sample-interval:
   *
   * Longest running time between two stored trajectory samples.
   */
  g_object_class_install_property (gobject_class, PROP_SAMPLE_INTERVAL,
      g_param_spec_double ("sample-interval", "Sample interval",
          "A trajectory sample at least every this many seconds", 0.01, 60.0,
          DEFAULT_SAMPLE_INTERVAL, rw));
  /**
   * GstPpdDiarySink:sample-distance:
   *
   * Longest distance between two stored trajectory samples. With the
   * defaults an hour at 100 km/h stores 7200 + 20000 samples, about 1 MB.
   */
  g_object_class_install_property (gobject_class, PROP_SAMPLE_DISTANCE,
      g_param_spec_double ("sample-distance", "Sample distance",
          "A trajectory sample at least every this many metres travelled",
          0.1, 10000.0, DEFAULT_SAMPLE_DISTANCE, rw));
  /**
   * GstPpdDiarySink:commit-interval:
   *
   * Running time between commits of the trajectory (events are committed
   * at once); what a crash can lose of the trajectory at most.
   */
  g_object_class_install_property (gobject_class, PROP_COMMIT_INTERVAL,
      g_param_spec_double ("commit-interval", "Commit interval",
          "Seconds of running time between trajectory commits", 0.0, 600.0,
          DEFAULT_COMMIT_INTERVAL, rw));
  /**
   * GstPpdDiarySink:max-size:
   *
   * Largest size the diary file may grow to, in bytes; writes beyond fail
   * as on a full disk (a warning, the video goes on). 0: no limit.
   */
  g_object_class_install_property (gobject_class, PROP_MAX_SIZE,
      g_param_spec_uint64 ("max-size", "Maximum size",
          "Largest diary file in bytes (0: unlimited)", 0, G_MAXINT64,
          DEFAULT_MAX_SIZE, rw));
  /**
   * GstPpdDiarySink:drive-id:
   *
   * Row id of the drive being written in the diary's drives table; 0 until
   * the first buffer (or when the diary cannot be written).
   */
  g_object_class_install_property (gobject_class, PROP_DRIVE_ID,
      g_param_spec_int64 ("drive-id", "Drive id",
          "Id of the drive being written (0: none yet)", 0, G_MAXINT64, 0,
          (GParamFlags) (G_PARAM_READABLE | G_PARAM_STATIC_STRINGS)));
  /**
   * GstPpdDiarySink:clip-folder:
   *
   * Where the sink writes a WebM clip of every event (created if missing);
   * empty: no clips. The diary stores each clip's path relative to its own
   * folder, so a clip folder inside it (e.g. `clips` beside `diary.db`)
   * moves with the diary and is what the viewer serves.
   */
  g_object_class_install_property (gobject_class, PROP_CLIP_FOLDER,
      g_param_spec_string ("clip-folder", "Clip folder",
          "Folder to write a WebM clip of every event into (empty: no clips)", NULL, rw));
  /**
   * GstPpdDiarySink:pre-roll:
   *
   * Seconds of video in a clip before its event's start (the clip starts
   * at the keyframe at or before, at most a second earlier).
   */
  g_object_class_install_property (gobject_class, PROP_PRE_ROLL,
      g_param_spec_double ("pre-roll", "Pre-roll",
          "Seconds of video before the event's start in its clip", 0, 60, DEFAULT_PRE_ROLL, rw));
  /**
   * GstPpdDiarySink:post-roll:
   *
   * Seconds of video in a clip after its event's end.
   */
  g_object_class_install_property (gobject_class, PROP_POST_ROLL,
      g_param_spec_double ("post-roll", "Post-roll",
          "Seconds of video after the event's end in its clip", 0, 60, DEFAULT_POST_ROLL, rw));

  /**
   * GstPpdDiarySink:vehicle:
   *
   * The car, stored on the drive (a fleet's diary filters by it: `ppd-diary
   * search --vehicle`). Unset or empty: the host name, as #GstPpdMqtt:vehicle
   * names the car on the broker, so that one recorder per car needs
   * neither set.
   */
  g_object_class_install_property (gobject_class, PROP_VEHICLE,
      g_param_spec_string ("vehicle", "Vehicle",
          "The car, stored on the drive (default: the host name)", NULL, rw));
  /**
   * GstPpdDiarySink:driver:
   *
   * Who drives, stored on the drive; unset or empty: not known (NULL in the
   * diary).
   */
  g_object_class_install_property (gobject_class, PROP_DRIVER,
      g_param_spec_string ("driver", "Driver",
          "Who drives, stored on the drive (default: not known)", NULL, rw));

  /**
   * GstPpdDiarySink:drain-timeout:
   *
   * The diary is written by a thread of the sink's own, so that a slow or
   * silent server (or a locked file) never holds a frame up. At the end of
   * the stream the sink waits this long for it to take what is still
   * queued before EOS goes on; at stop, what it has not taken by then
   * (after waiting this long again when no EOS came) is lost, with a
   * warning.
   */
  g_object_class_install_property (gobject_class, PROP_DRAIN_TIMEOUT,
      g_param_spec_double ("drain-timeout", "Drain timeout",
          "Seconds to wait at the end of the stream for the diary to take what is queued",
          0.0, 3600.0, DEFAULT_DRAIN_TIMEOUT, rw));

  /**
   * GstPpdDiarySink::add-clip:
   * @sink: the element
   * @event_id: the stream's id of the event (#PpdEvent.id)
   * @location: path of the clip file
   * @stream_start: stream time of the clip's first frame, ns
   * @stream_end: stream time of its last frame, ns
   *
   * Records a clip of an event of the current drive. If the event is not
   * stored yet the clip waits for it (up to 256 clips). Any thread.
   *
   * Returns: %TRUE when the clip was accepted
   */
  signals[SIGNAL_ADD_CLIP] = g_signal_new_class_handler ("add-clip",
      G_TYPE_FROM_CLASS (klass), (GSignalFlags) (G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
      G_CALLBACK (gst_ppd_diary_sink_add_clip), NULL, NULL, NULL,
      G_TYPE_BOOLEAN, 4, G_TYPE_UINT64, G_TYPE_STRING, G_TYPE_UINT64, G_TYPE_UINT64);

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_set_static_metadata (element_class, "ppd driving diary sink",
      "Sink/Analyzer",
      "Stores the drive's trajectory, events and their actors in an SQLite diary",
      "ppd developers");

  sink_class->start = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_start);
  sink_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_stop);
  sink_class->render = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_render);
  sink_class->event = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_event);
  sink_class->get_caps = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_get_caps);
  sink_class->unlock = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_unlock);
  sink_class->unlock_stop = GST_DEBUG_FUNCPTR (gst_ppd_diary_sink_unlock_stop);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_diary_sink_debug, "ppddiarysink", 0,
      "ppd driving diary sink");
}

static void
gst_ppd_diary_sink_init (GstPpdDiarySink * self)
{
  self->location = g_strdup (DEFAULT_LOCATION);
  self->sample_interval = DEFAULT_SAMPLE_INTERVAL;
  self->sample_distance = DEFAULT_SAMPLE_DISTANCE;
  self->commit_interval = DEFAULT_COMMIT_INTERVAL;
  self->max_size = DEFAULT_MAX_SIZE;
  self->pre_roll = DEFAULT_PRE_ROLL;
  self->post_roll = DEFAULT_POST_ROLL;
  self->drain_timeout = DEFAULT_DRAIN_TIMEOUT;
  /* A recorder, not a renderer: as fast as upstream goes (like filesink). */
  gst_base_sink_set_sync (GST_BASE_SINK (self), FALSE);
  /* Nothing reads our last frame; holding one would pin a video buffer. */
  gst_base_sink_set_last_sample_enabled (GST_BASE_SINK (self), FALSE);
}
