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
#include "ppdbundled.h"
#include "ppdclock.h"
#include "ppdelement.h"
#include "ppdlibmeta.h"
#include "ppdproperties.h"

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
  /* The recogniser's clock only goes forward (ppdclock.h). */
  PpdClock clock;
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

PPD_FILTER_PAD_TEMPLATES ("ANY");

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
    path = ppd_bundled_model (DEFAULT_MODEL_NAME);
    if (path.empty ()) {
      GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
          ("The bundled events model is missing."),
          ("looked for %s in %s and %s", DEFAULT_MODEL_NAME, PPD_BUNDLED_MODEL_DIRS));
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
    PpdEvent e = ppd_meta_event (d, &trans->segment);
    if (meta)
      ppd_event_meta_add_event (meta, &e);

    GstStructure *s = ppd_event_to_structure (&e);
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
  /* Time that went back (or stood still) would give intervals that end
   * before they start: such frames are not used until time passes the
   * latest one again. */
  const ppd::FrameTime ft = ppd_clock_frame (st->clock, GST_ELEMENT (self), &trans->segment,
      buffer, "frames before the latest time are not used for events");
  if (!ft.first && ft.behind)
    return GST_FLOW_OK;
  const double t = ft.t;
  const ppd::ev::FrameObs f = ppd_lib_frame_obs ((int64_t) n, t, *ego,
      ppd_buffer_get_tracks_meta (buffer));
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
  const gchar *reason = NULL;
  if (st && ppd_gap_event_parse (event, NULL, NULL, &reason)) {
    if (g_strcmp0 (reason, PPD_GAP_REASON_SCENE_CUT) == 0) {
      GST_INFO_OBJECT (self, "scene cut: the events going on end here");
      report (self, NULL, st->recogniser->cut ());
    }
  }
  /* After a flush (a seek) running time starts again: so does recognition. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP && st) {
    const ppd::ev::Model model = st->recogniser->model ();
    st->recogniser = std::make_unique<ppd::ev::Recogniser> (model, st->options);
  }
  if (st)
    ppd_clock_sink_event (st->clock, event);
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_events_parent_class)->sink_event (trans, event);
}

#define EVENTS(member) PPD_MEMBER (GstPpdEvents, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_MODEL, "model", "Model",
      "Events model written by ppd-train (default: the one that comes with ppd, "
      "trained from the simulator's scenario library)", EVENTS (model), NULL),
  ppd_property_number (PROP_THRESHOLD, "threshold", "Threshold",
      "P(event | video) from which an event is reported, for every event "
      "(-1: each event's own threshold in the model)",
      EVENTS (threshold), -1, 1, DEFAULT_THRESHOLD),
  ppd_property_number (PROP_LOOKBACK, "look-back", "Look-back",
      "Seconds of sub-events and ego motion kept (bounds memory; -1: the model's)",
      EVENTS (lookback), -1, 3600, DEFAULT_LOOKBACK),
  ppd_property_boolean (PROP_PROBABILISTIC, "probabilistic", "Probabilistic",
      "Probabilistic trees (paper 7.3) with the threshold; FALSE: the "
      "deterministic trees (7.2)", EVENTS (probabilistic), DEFAULT_PROBABILISTIC),
};

static void
gst_ppd_events_class_init (GstPpdEventsClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdEvents::state >;

  ppd_element_class_describe (element_class, "ppd driving events", "Filter/Analyzer",
      "Recognises driving events from ego-motion and track metas and attaches PpdEventMeta",
      &sink_template, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_events_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_events_stop);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_ppd_events_transform_ip);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_events_sink_event);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_events_debug, "ppdevents", 0, "ppd driving events");
}

static void
gst_ppd_events_init (GstPpdEvents * self)
{
  ppd_properties_init (self);
  gst_base_transform_set_in_place (GST_BASE_TRANSFORM (self), TRUE);
}
