/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdevents
 * @title: ppdevents
 *
 * Recognises driving events (Ryoo et al., section 7) from the ego motion
 * (#PpdEgoMotionMeta, from ppdodometry) and the tracks (#PpdTracksMeta, from
 * ppdtrack) of each buffer: atomic sub-events by Bayesian classifiers over
 * sliding windows, then one learned spatio-temporal relationship tree per
 * event, evaluated probabilistically (or deterministically with
 * `probabilistic=false`). Video passes through untouched, in any format.
 *
 * When an event is recognised (at most 2 s after it ends) the buffer being
 * processed gets a #PpdEventMeta with it and its context (interval, mean
 * speed, ego positions, distance, actor tracks, cause, stop distance and peak
 * deceleration), and the element posts an element message named `ppd-event`:
 *
 * - `id` (guint64): identity of the event in the stream. An event is posted
 *   again with the same id when a later detection continues it (the same
 *   actor, starting within a second of its end): its interval and context are
 *   then the updated ones, and consumers replace what they had for that id
 *   (ppddiarysink updates the row, ppdeventclips lengthens the clip).
 * - `type` (string): `sudden-stop-pedestrian`, `overtake`, … or a taught name
 * - `start`, `end` (GstClockTime): the interval, running time
 * - `stream-start`, `stream-end` (GstClockTime): the interval, stream time
 * - `confidence` (gdouble): P(event | video)
 * - `actors` (GstValueArray of guint64): track ids taking part
 * - `cause` (string): `pedestrian`, `vehicle` or `none`
 * - `mean-speed`, `distance` (gdouble): m/s, m
 * - `start-x`, `start-z`, `end-x`, `end-z` (gdouble): ego position, drive frame, m
 * - `stop-distance`, `peak-deceleration` (gdouble): m, m/s²
 *
 * Events that end with the stream are posted as messages at EOS and sent
 * downstream, before the EOS, as custom events named `ppd-event` with the
 * same fields (there is no buffer left to carry them). `model` takes a model file written by
 * ppd-train; by default the one trained from the simulator's scenario
 * library that comes with ppd. A buffer without ego motion is passed on and
 * ignored (one warning).
 *
 * Intervals come from the buffers' running time, so dropped frames change
 * nothing but the sampling. A gap in the video (ppdsrc's `ppd-gap`) needs
 * nothing here: the speeds come from ppdodometry, which measures them
 * afresh after it, and the recogniser's windows are in time, so the frames
 * before and after the gap keep their own times (starting the recogniser
 * again instead was measured to lose a long stop recorded whole 6 s after a
 * gap). A scene cut is another matter (ppdodometry's `ppd-gap` with the
 * reason "scene cut": the picture jumped to another shot): every event
 * going on ends with the last frame before it, and none after it continues
 * or overlaps one before.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! ppdodometry !
 *     ppddetect ! ppdtrack ! ppdevents ! ppdmetadump location=diary.jsonl ! fakesink
 * ]| writes the recognised events of a drive with the other metas.
 */
#include "gstppdevents.h"
#include "ppdgap.h"

#include "ppd/events/recogniser.hpp"

#include <ppd/ppdmeta.h>

#include <memory>
#include <string>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_events_debug);
#define GST_CAT_DEFAULT gst_ppd_events_debug

#define DEFAULT_THRESHOLD -1.0
#define DEFAULT_LOOKBACK 60.0
#define DEFAULT_PROBABILISTIC TRUE
#define DEFAULT_MODEL_NAME "events-default.json"

enum {
  PROP_0,
  PROP_MODEL,
  PROP_THRESHOLD,
  PROP_LOOKBACK,
  PROP_PROBABILISTIC,
};

/* What the element keeps while running. */
struct EventsState {
  std::unique_ptr<ppd::ev::Recogniser> recogniser;
  ppd::ev::RecogniserOptions options;
  guint64 frames = 0;
  bool warned_no_ego = false;
  /* The recogniser's clock only goes forward: the last frame's time, s. */
  bool have_time = false;
  double last_time = 0, last_step = 1.0 / 30;
  guint64 backwards = 0;
  bool warned_untimed = false;
  /* Detections that failed their event's definition. */
  guint64 rejected = 0;
};

struct _GstPpdEvents {
  GstBaseTransform parent;

  /* properties, under the object lock */
  gchar *model;
  gdouble threshold;
  gdouble lookback;
  gboolean probabilistic;

  EventsState *state;
};

G_DEFINE_TYPE (GstPpdEvents, gst_ppd_events, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE (ppdevents, "ppdevents", GST_RANK_NONE, GST_TYPE_PPD_EVENTS);

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);

static void
gst_ppd_events_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstPpdEvents *self = GST_PPD_EVENTS (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODEL:
      g_free (self->model);
      self->model = g_value_dup_string (value);
      break;
    case PROP_THRESHOLD:
      self->threshold = g_value_get_double (value);
      break;
    case PROP_LOOKBACK:
      self->lookback = g_value_get_double (value);
      break;
    case PROP_PROBABILISTIC:
      self->probabilistic = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_ppd_events_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstPpdEvents *self = GST_PPD_EVENTS (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODEL:
      g_value_set_string (value, self->model);
      break;
    case PROP_THRESHOLD:
      g_value_set_double (value, self->threshold);
      break;
    case PROP_LOOKBACK:
      g_value_set_double (value, self->lookback);
      break;
    case PROP_PROBABILISTIC:
      g_value_set_boolean (value, self->probabilistic);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static gboolean
gst_ppd_events_start (GstBaseTransform * trans)
{
  GstPpdEvents *self = GST_PPD_EVENTS (trans);

  GST_OBJECT_LOCK (self);
  std::string path = self->model ? self->model : "";
  ppd::ev::RecogniserOptions opt;
  opt.threshold = self->threshold;
  opt.lookback = self->lookback;
  opt.probabilistic = self->probabilistic;
  GST_OBJECT_UNLOCK (self);

  /* The model ppd-train built from the scenario library: from the source tree
   * when uninstalled, else where meson installed it. */
  if (path.empty ()) {
    for (const char *dir : { PPD_MODEL_SOURCE_DIR, PPD_MODEL_INSTALL_DIR }) {
      gchar *p = g_build_filename (dir, DEFAULT_MODEL_NAME, NULL);
      if (path.empty () && g_file_test (p, G_FILE_TEST_EXISTS))
        path = p;
      g_free (p);
    }
    if (path.empty ()) {
      GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
          ("The bundled events model is missing."),
          ("looked for %s in %s and %s", DEFAULT_MODEL_NAME, PPD_MODEL_SOURCE_DIR,
              PPD_MODEL_INSTALL_DIR));
      return FALSE;
    }
  }
  auto *st = new EventsState ();
  try {
    const ppd::ev::Model model = ppd::ev::Model::load (path);
    st->recogniser = std::make_unique<ppd::ev::Recogniser> (model, opt);
    st->options = opt;
  } catch (const std::exception & e) {
    delete st;
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
        ("Cannot load the events model: %s", e.what ()), (NULL));
    return FALSE;
  }
  GST_INFO_OBJECT (self, "model %s: %zu events", path.c_str (),
      st->recogniser->model ().events.size ());
  delete self->state;
  self->state = st;
  return TRUE;
}

static gboolean
gst_ppd_events_stop (GstBaseTransform * trans)
{
  GstPpdEvents *self = GST_PPD_EVENTS (trans);
  if (self->state && self->state->rejected)
    GST_INFO_OBJECT (self, "%" G_GUINT64_FORMAT " detections failed their "
        "event's definition and were not reported", self->state->rejected);
  delete self->state;
  self->state = NULL;
  return TRUE;
}

static ppd::ev::ObjectClass
to_class (PpdObjectClass c)
{
  switch (c) {
    case PPD_OBJECT_CLASS_PEDESTRIAN:
      return ppd::ev::ObjectClass::Pedestrian;
    case PPD_OBJECT_CLASS_VEHICLE:
      return ppd::ev::ObjectClass::Vehicle;
    case PPD_OBJECT_CLASS_CYCLIST:
      return ppd::ev::ObjectClass::Cyclist;
    default:
      return ppd::ev::ObjectClass::None;
  }
}

static PpdObjectClass
to_meta_class (ppd::ev::ObjectClass c)
{
  return (PpdObjectClass) c;  /* the same numbers, see observation.hpp */
}

static GstClockTime
to_clock (double seconds)
{
  return seconds <= 0 ? 0 : (GstClockTime) (seconds * GST_SECOND + 0.5);
}

/* Stream time of a running time, through the input segment. */
static GstClockTime
to_stream_time (GstBaseTransform * trans, GstClockTime running)
{
  const GstSegment *seg = &trans->segment;
  if (seg->format != GST_FORMAT_TIME)
    return GST_CLOCK_TIME_NONE;
  const GstClockTime pos = gst_segment_position_from_running_time (seg, GST_FORMAT_TIME, running);
  return GST_CLOCK_TIME_IS_VALID (pos) ?
      gst_segment_to_stream_time (seg, GST_FORMAT_TIME, pos) : GST_CLOCK_TIME_NONE;
}

/* What the definitions turned down (docs/events.md, "Checks at report
 * time"): counted, and said why at debug level. */
static void
log_rejections (GstPpdEvents * self)
{
  EventsState *st = self->state;
  for (const ppd::ev::Rejection & r : st->recogniser->takeRejections ()) {
    st->rejected++;
    std::string actors;
    for (uint64_t a : r.actors)
      actors += (actors.empty () ? ", track " : ",") + std::to_string (a);
    GST_DEBUG_OBJECT (self, "not reported (%" G_GUINT64_FORMAT " so far): %s "
        "from %.2f s to %.2f s, P = %.3f%s: %s", st->rejected, r.event.c_str (),
        r.start, r.end, r.confidence, actors.c_str (),
        ppd::ev::definitionFailureName (r.why));
  }
}

static void
report (GstPpdEvents * self, GstBuffer * buffer, const std::vector<ppd::ev::Detection> &found)
{
  log_rejections (self);
  GstBaseTransform *trans = GST_BASE_TRANSFORM (self);
  PpdEventMeta *meta = buffer && !found.empty () ? ppd_buffer_add_event_meta (buffer) : NULL;
  for (const ppd::ev::Detection & d : found) {
    PpdEvent e;
    ppd_event_init (&e);
    e.id = d.id;
    ppd_event_set_event_type_name (&e, d.event.c_str ());
    e.complete = TRUE;
    e.start_running_time = to_clock (d.start);
    e.end_running_time = to_clock (d.end);
    e.start_stream_time = to_stream_time (trans, e.start_running_time);
    e.end_stream_time = to_stream_time (trans, e.end_running_time);
    e.confidence = d.confidence;
    for (guint64 a : d.actors)
      ppd_event_add_actor (&e, a);
    e.cause = to_meta_class (d.cause);
    e.mean_speed = d.mean_speed;
    e.distance = d.distance;
    e.start_x = d.start_x;
    e.start_z = d.start_z;
    e.end_x = d.end_x;
    e.end_z = d.end_z;
    e.stop_distance = d.stop_distance;
    e.peak_deceleration = d.peak_deceleration;
    if (meta)
      ppd_event_meta_add_event (meta, &e);

    GValue actors = G_VALUE_INIT;
    gst_value_array_init (&actors, e.n_actors);
    for (guint i = 0; i < e.n_actors; i++) {
      GValue v = G_VALUE_INIT;
      g_value_init (&v, G_TYPE_UINT64);
      g_value_set_uint64 (&v, e.actors[i]);
      gst_value_array_append_and_take_value (&actors, &v);
    }
    GstStructure *s = gst_structure_new ("ppd-event",
        "id", G_TYPE_UINT64, e.id,
        "type", G_TYPE_STRING, d.event.c_str (),
        "start", G_TYPE_UINT64, e.start_running_time,
        "end", G_TYPE_UINT64, e.end_running_time,
        "stream-start", G_TYPE_UINT64, e.start_stream_time,
        "stream-end", G_TYPE_UINT64, e.end_stream_time,
        "confidence", G_TYPE_DOUBLE, d.confidence,
        "cause", G_TYPE_STRING, ppd::ev::objectClassName (d.cause),
        "mean-speed", G_TYPE_DOUBLE, d.mean_speed,
        "distance", G_TYPE_DOUBLE, d.distance,
        "start-x", G_TYPE_DOUBLE, d.start_x,
        "start-z", G_TYPE_DOUBLE, d.start_z,
        "end-x", G_TYPE_DOUBLE, d.end_x,
        "end-z", G_TYPE_DOUBLE, d.end_z,
        "stop-distance", G_TYPE_DOUBLE, d.stop_distance,
        "peak-deceleration", G_TYPE_DOUBLE, d.peak_deceleration, NULL);
    gst_structure_take_value (s, "actors", &actors);
    /* At EOS no buffer is left to carry the event: it goes downstream as a
     * custom event too, so that downstream elements (ppddiarysink,
     * ppdeventclips) see it. */
    if (!buffer)
      gst_pad_push_event (GST_BASE_TRANSFORM_SRC_PAD (trans),
          gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM, gst_structure_copy (s)));
    GST_INFO_OBJECT (self, "%s from %.2f s to %.2f s, P = %.3f", d.event.c_str (),
        d.start, d.end, d.confidence);
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self), s));
  }
}

static GstFlowReturn
gst_ppd_events_transform_ip (GstBaseTransform * trans, GstBuffer * buffer)
{
  GstPpdEvents *self = GST_PPD_EVENTS (trans);
  EventsState *st = self->state;
  const guint64 n = st->frames++;

  PpdEgoMotionMeta *ego = ppd_buffer_get_ego_motion_meta (buffer);
  if (!ego) {
    if (!st->warned_no_ego) {
      st->warned_no_ego = true;
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("No ego motion on the buffers: put ppdodometry before ppdevents."),
          ("frame %" G_GUINT64_FORMAT " has no PpdEgoMotionMeta; such frames are skipped", n));
    }
    return GST_FLOW_OK;
  }
  ppd::ev::FrameObs f;
  f.index = (int64_t) n;
  GstClockTime pts = GST_BUFFER_PTS (buffer);
  GstClockTime rt = GST_CLOCK_TIME_IS_VALID (pts) && trans->segment.format == GST_FORMAT_TIME ?
      gst_segment_to_running_time (&trans->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  /* A frame without a timestamp comes one frame step after the last (the
   * first ones: 30 per second). */
  if (GST_CLOCK_TIME_IS_VALID (rt)) {
    f.t = (double) rt / GST_SECOND;
  } else {
    f.t = st->have_time ? st->last_time + st->last_step : n / 30.0;
    if (!st->warned_untimed) {
      st->warned_untimed = true;
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("Frames without timestamps: each taken as %.3f s after the one before.",
              st->last_step), ("first on frame %" G_GUINT64_FORMAT, n));
    }
  }
  /* Time that went back (or stood still) would give intervals that end
   * before they start: such frames are not used until time passes the
   * last one again. */
  if (st->have_time && f.t <= st->last_time) {
    if (f.t < st->last_time && st->backwards++ == 0)
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("Timestamps went backwards (from %.3f s to %.3f s): frames before the "
              "latest time are not used for events.", st->last_time, f.t),
          ("frame %" G_GUINT64_FORMAT, n));
    return GST_FLOW_OK;
  }
  if (st->have_time && f.t - st->last_time < 1.0)
    st->last_step = f.t - st->last_time;
  st->have_time = true;
  st->last_time = f.t;
  f.ego_valid = ego->valid;
  f.x = ego->x;
  f.z = ego->z;
  f.yaw = ego->yaw;
  f.speed = ego->speed;
  f.accel = ego->accel_long;
  f.yaw_rate = ego->yaw_rate;
  PpdTracksMeta *tracks = ppd_buffer_get_tracks_meta (buffer);
  for (guint i = 0; tracks && i < tracks->n_tracks; i++) {
    const PpdTrack & t = tracks->tracks[i];
    if (t.state == PPD_TRACK_STATE_TENTATIVE)
      continue;
    ppd::ev::TrackObs o;
    o.id = t.id;
    o.cls = to_class (t.object_class);
    o.x = t.ego_x;
    o.z = t.ego_z;
    o.vx = t.ego_vx;
    o.vz = t.ego_vz;
    o.world_x = t.world_x;
    o.world_z = t.world_z;
    o.predicted = t.state == PPD_TRACK_STATE_LOST;
    o.matched = t.missed == 0;
    o.box_w = t.w;
    o.box_h = t.h;
    f.tracks.push_back (o);
  }
  report (self, buffer, st->recogniser->push (f));
  return GST_FLOW_OK;
}

static gboolean
gst_ppd_events_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstPpdEvents *self = GST_PPD_EVENTS (trans);
  EventsState *st = self->state;
  if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && st)
    report (self, NULL, st->recogniser->finish ());
  /* A scene cut: what is going on ends before it, ahead of the gap event. */
  if (st && ppd_gap_event_parse (event, NULL, NULL)) {
    const gchar *reason = gst_structure_get_string (gst_event_get_structure (event), "reason");
    if (g_strcmp0 (reason, PPD_GAP_REASON_SCENE_CUT) == 0) {
      GST_INFO_OBJECT (self, "scene cut: the events going on end here");
      report (self, NULL, st->recogniser->cut ());
    }
  }
  /* After a flush (a seek) running time starts again: so does recognition. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP && st) {
    const ppd::ev::Model model = st->recogniser->model ();
    st->recogniser = std::make_unique<ppd::ev::Recogniser> (model, st->options);
    st->have_time = false;
  }
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_events_parent_class)->sink_event (trans, event);
}

static void
gst_ppd_events_finalize (GObject * object)
{
  GstPpdEvents *self = GST_PPD_EVENTS (object);
  g_free (self->model);
  delete self->state;
  G_OBJECT_CLASS (gst_ppd_events_parent_class)->finalize (object);
}

static void
gst_ppd_events_class_init (GstPpdEventsClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags rw = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);

  gobject_class->set_property = gst_ppd_events_set_property;
  gobject_class->get_property = gst_ppd_events_get_property;
  gobject_class->finalize = gst_ppd_events_finalize;

  g_object_class_install_property (gobject_class, PROP_MODEL,
      g_param_spec_string ("model", "Model",
          "Events model written by ppd-train (default: the one that comes with ppd, "
          "trained from the simulator's scenario library)", NULL, rw));
  g_object_class_install_property (gobject_class, PROP_THRESHOLD,
      g_param_spec_double ("threshold", "Threshold",
          "P(event | video) from which an event is reported, for every event "
          "(-1: each event's own threshold in the model)", -1, 1, DEFAULT_THRESHOLD, rw));
  g_object_class_install_property (gobject_class, PROP_LOOKBACK,
      g_param_spec_double ("look-back", "Look-back",
          "Seconds of sub-events and ego motion kept (bounds memory; -1: the model's)",
          -1, 3600, DEFAULT_LOOKBACK, rw));
  g_object_class_install_property (gobject_class, PROP_PROBABILISTIC,
      g_param_spec_boolean ("probabilistic", "Probabilistic",
          "Probabilistic trees (paper 7.3) with the threshold; FALSE: the "
          "deterministic trees (7.2)", DEFAULT_PROBABILISTIC, rw));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "ppd driving events",
      "Filter/Analyzer",
      "Recognises driving events from ego-motion and track metas and attaches PpdEventMeta",
      "ppd developers");

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_events_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_events_stop);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_ppd_events_transform_ip);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_events_sink_event);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_events_debug, "ppdevents", 0, "ppd driving events");
}

static void
gst_ppd_events_init (GstPpdEvents * self)
{
  self->threshold = DEFAULT_THRESHOLD;
  self->lookback = DEFAULT_LOOKBACK;
  self->probabilistic = DEFAULT_PROBABILISTIC;
  gst_base_transform_set_in_place (GST_BASE_TRANSFORM (self), TRUE);
}
