/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdsrc
 * @title: ppdsrc
 *
 * A video source that survives its camera going away: decodes the video of
 * `uri` (uridecodebin inside: RTSP, HTTP, files) and, when a live source
 * stops — an error (the server went away, the connection was refused), the
 * end of the stream, or no video for `timeout` seconds (a network cut) — tears
 * the source down and builds it again after `retry-delay` seconds, doubling
 * the wait after each failed attempt up to `max-retry-delay`, until video
 * flows again (or `max-retries` attempts failed: then an error). A rebuilt
 * source has `connect-timeout` seconds for its first frame: an RTSP session's
 * handshake, the wait for a keyframe and the decoder's start take longer than
 * the pause between two frames of a running stream. Time in PAUSED, and time
 * a buffer spends held downstream (a sink prerolling, a full queue), is not
 * time without video.
 *
 * Downstream sees one stream: the same pad, one stream-start, running time
 * that only goes forward (a rebuilt source's segment is shifted when its
 * running time would go back). Before the first buffer after the gap the
 * element sends a `ppd-gap` custom downstream event, and posts an element
 * message of the same name, with `lost` (running time of the last buffer
 * before), `resumed` (of the first after) and `reason`; that buffer is
 * marked DISCONT. ppdodometry, ppdtrack and ppdevents start their
 * measurements again at a gap, and ppddiarysink records it. When the source
 * is lost the element posts a warning and a `ppd-source-lost` element
 * message (`reason`, `retry-in` seconds).
 *
 * Before the first frame, and for sources that are not live (a file), errors
 * and the end of the stream pass unchanged: a wrong address fails at once.
 * EOS sent to the element (gst-launch-1.0 -e, Ctrl-C in ppd-record) ends the
 * stream also during a gap.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -e ppdsrc uri=rtsp://192.168.1.20:8554/cam timeout=3 ! queue leaky=downstream
 *     max-size-buffers=2 ! videoconvert ! ppdodometry ! ppddetect ! ppdtrack ! ppdevents !
 *     ppddiarysink location=diary.db
 * ]| records a network camera into the diary, reconnecting when it goes away.
 */
#include "gstppdsrc.h"
#include "ppdelement.h"
#include "ppdproperties.h"

#include <ppd/ppdgap.h>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_src_debug);
#define GST_CAT_DEFAULT gst_ppd_src_debug

#define DEFAULT_TIMEOUT 3.0
#define DEFAULT_CONNECT_TIMEOUT 10.0
#define DEFAULT_RETRY_DELAY 0.5
#define DEFAULT_MAX_RETRY_DELAY 3.0
#define DEFAULT_MAX_RETRIES -1
#define DEFAULT_LATENCY 200
#define WATCH_PERIOD_US (100 * G_TIME_SPAN_MILLISECOND)

enum {
  PROP_0,
  PROP_URI,
  PROP_TIMEOUT,
  PROP_CONNECT_TIMEOUT,
  PROP_RETRY_DELAY,
  PROP_MAX_RETRY_DELAY,
  PROP_MAX_RETRIES,
  PROP_LATENCY,
  PROP_RECONNECTIONS,
};

typedef enum {
  SOURCE_IDLE,                  /* not started */
  SOURCE_RUNNING,               /* a source is in the bin */
  SOURCE_WAITING,               /* lost; the next attempt at retry_at_us */
  SOURCE_STOPPING,              /* the watchdog is to end */
} SourceState;

struct _GstPpdSrc {
  GstBin parent;

  GstPad *srcpad;
  /* Our sink pad for the current source's video; not on the element, so
   * that sources come and go behind the one src pad. */
  GstPad *inner;

  /* properties, under the object lock */
  gchar *uri;
  gdouble timeout, connect_timeout, retry_delay, max_retry_delay;
  gint max_retries;
  guint latency;

  /* Held while the inner source is built, removed, or has its state set:
   * the watchdog's rebuilds and the element's own state changes take turns. */
  GMutex source_lock;

  /* `lock` (and `cond`, for the watchdog) guard these */
  GMutex lock;
  GCond cond;
  GThread *watchdog;
  SourceState state;
  GstElement *child;            /* the current uridecodebin, owned by the bin */
  gboolean linked;              /* its video pad is linked to `inner` */
  gboolean live;
  gboolean flowing;             /* video came since the start: reconnection armed */
  gboolean eos_requested;
  gboolean lost;                /* the child failed or ended */
  gchar *lost_reason;
  gint64 last_data_us;          /* monotonic time of the last buffer in or out */
  gboolean pushing;             /* a buffer is downstream: held there, not lost */
  gint64 retry_at_us;
  gdouble delay;                /* the current back-off, s */
  gint attempts;                /* rebuilds since video last flowed */
  guint reconnections;
  gboolean rebuilt;             /* the next segment and buffer come after a gap */
  gboolean source_committed;    /* a managed source finished an ASYNC state change */

  /* streaming thread */
  gboolean have_stream_start;
  GstSegment segment;           /* the current source's */
  gboolean segment_pending;     /* a rebuilt source's, held until its first buffer */
  GstClockTime last_rt;         /* running time of the last buffer out */
  GstClockTime last_st;         /* and its stream time */
};

G_DEFINE_TYPE (GstPpdSrc, gst_ppd_src, GST_TYPE_BIN);
GST_ELEMENT_REGISTER_DEFINE (ppdsrc, "ppdsrc", GST_RANK_NONE, GST_TYPE_PPD_SRC);

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw(ANY)"));
/* The inner pad's: whatever the decoder gives. */
static GstStaticPadTemplate inner_template = GST_STATIC_PAD_TEMPLATE ("inner",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw(ANY)"));

static void
read_reconnections (GObject * object, GValue * value)
{
  GstPpdSrc *self = GST_PPD_SRC (object);
  g_mutex_lock (&self->lock);
  g_value_set_uint (value, self->reconnections);
  g_mutex_unlock (&self->lock);
}

#define SRC(member) PPD_MEMBER (GstPpdSrc, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_URI, "uri", "URI",
      "The video to read: rtsp://, http(s)://, file://", SRC (uri), NULL)
      .with_flags (PPD_PROPERTY_READY),
  ppd_property_number (PROP_TIMEOUT, "timeout", "Timeout",
      "Seconds without video after which a live source that has delivered is "
      "taken as lost and rebuilt", SRC (timeout), 0.1, 3600, DEFAULT_TIMEOUT),
  ppd_property_number (PROP_CONNECT_TIMEOUT, "connect-timeout", "Connect timeout",
      "Seconds a rebuilt source has to deliver its first frame before it is "
      "taken as failed (at least `timeout`)",
      SRC (connect_timeout), 0.1, 3600, DEFAULT_CONNECT_TIMEOUT),
  ppd_property_number (PROP_RETRY_DELAY, "retry-delay", "Retry delay",
      "Seconds between losing the source and the first attempt to rebuild it; "
      "doubled after each failed attempt", SRC (retry_delay), 0.0, 600, DEFAULT_RETRY_DELAY),
  ppd_property_number (PROP_MAX_RETRY_DELAY, "max-retry-delay", "Maximum retry delay",
      "The longest wait between two attempts, seconds",
      SRC (max_retry_delay), 0.0, 3600, DEFAULT_MAX_RETRY_DELAY),
  ppd_property_number (PROP_MAX_RETRIES, "max-retries", "Maximum retries",
      "Failed attempts in a row after which the element gives up with an "
      "error (-1: never)", SRC (max_retries), -1, G_MAXINT, DEFAULT_MAX_RETRIES),
  ppd_property_number (PROP_LATENCY, "latency", "Latency",
      "Jitter buffer of network sources (rtspsrc), milliseconds",
      SRC (latency), 0, 60000, DEFAULT_LATENCY).with_flags (PPD_PROPERTY_READY),
  ppd_property_number (PROP_RECONNECTIONS, "reconnections", "Reconnections",
      "How many times the source came back after a gap", ppd_no_member < guint > (), 0, G_MAXUINT,
      0).with_flags (PPD_PROPERTY_READONLY).read_by (read_reconnections),
};

/* --- the inner source ---------------------------------------------------- */

static void
on_source_setup (GstElement *, GstElement * source, gpointer data)
{
  GstPpdSrc *self = GST_PPD_SRC (data);
  GST_OBJECT_LOCK (self);
  const guint latency = self->latency;
  const gdouble timeout = self->timeout;
  GST_OBJECT_UNLOCK (self);
  GObjectClass *k = G_OBJECT_GET_CLASS (source);
  /* rtspsrc: a short jitter buffer, and a dead server must not hold the
   * teardown for its default 20 s. */
  if (g_object_class_find_property (k, "latency"))
    g_object_set (source, "latency", latency, NULL);
  if (g_object_class_find_property (k, "tcp-timeout"))
    g_object_set (source, "tcp-timeout", (guint64) (timeout * G_USEC_PER_SEC), NULL);
}

static void
on_pad_added (GstElement * decoder, GstPad * pad, gpointer data)
{
  GstPpdSrc *self = GST_PPD_SRC (data);
  GstCaps *caps = gst_pad_get_current_caps (pad);
  if (!caps)
    caps = gst_pad_query_caps (pad, NULL);
  const GstStructure *s = caps && !gst_caps_is_empty (caps) ? gst_caps_get_structure (caps, 0) : NULL;
  const bool video = s && g_str_has_prefix (gst_structure_get_name (s), "video/");
  if (caps)
    gst_caps_unref (caps);

  g_mutex_lock (&self->lock);
  const bool current = decoder == self->child && !self->linked;
  if (current && video) {
    /* The inner pad belongs to no element: no hierarchy to check. */
    const GstPadLinkReturn ret = gst_pad_link_full (pad, self->inner, GST_PAD_LINK_CHECK_NOTHING);
    self->linked = ret == GST_PAD_LINK_OK;
    if (!self->linked)
      GST_WARNING_OBJECT (self, "cannot link %s:%s: %s", GST_DEBUG_PAD_NAME (pad),
          gst_pad_link_get_name (ret));
  } else {
    GST_INFO_OBJECT (self, "not linking %s:%s", GST_DEBUG_PAD_NAME (pad));
  }
  g_mutex_unlock (&self->lock);
}

/* A new uridecodebin for the URI, in the bin; started by the caller. A
 * rebuilt source is `managed`: out of the bin's state changes, its state set
 * by the element itself (see manage_source_state), its ASYNC messages kept
 * in. A live bin that lost its state to a failing source's ASYNC_START would
 * start the next source only in PAUSED, and a pipeline going back to
 * PLAYING behind the watchdog's back would restart a source being removed. */
static GstElement *
add_source (GstPpdSrc * self, gboolean managed)
{
  GST_OBJECT_LOCK (self);
  gchar *uri = g_strdup (self->uri);
  GST_OBJECT_UNLOCK (self);
  GstElement *dec = gst_element_factory_make ("uridecodebin", NULL);
  if (!dec) {
    g_free (uri);
    return NULL;
  }
  GstCaps *caps = gst_caps_from_string ("video/x-raw(ANY)");
  g_object_set (dec, "uri", uri, "caps", caps, "expose-all-streams", FALSE, NULL);
  gst_caps_unref (caps);
  g_free (uri);
  g_signal_connect (dec, "source-setup", G_CALLBACK (on_source_setup), self);
  g_signal_connect (dec, "pad-added", G_CALLBACK (on_pad_added), self);
  if (managed)
    gst_element_set_locked_state (dec, TRUE);
  g_mutex_lock (&self->lock);
  self->child = dec;
  self->linked = FALSE;
  g_mutex_unlock (&self->lock);
  gst_bin_add (GST_BIN (self), dec);
  /* The bin is a source while a source is in it; the pipeline sends EOS
   * only to sources, also during a gap. */
  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SOURCE);
  return dec;
}

/* A managed source to `state`, on the element's clock times, as the bin
 * would do for a child it manages. Called with source_lock. */
static GstStateChangeReturn
set_managed_state (GstPpdSrc * self, GstElement * dec, GstState state)
{
  gst_element_set_base_time (dec, gst_element_get_base_time (GST_ELEMENT (self)));
  gst_element_set_start_time (dec, gst_element_get_start_time (GST_ELEMENT (self)));
  const GstStateChangeReturn ret = gst_element_set_state (dec, state);
  if (ret == GST_STATE_CHANGE_FAILURE)
    GST_WARNING_OBJECT (self, "could not set %s to %s", GST_ELEMENT_NAME (dec),
        gst_element_state_get_name (state));
  return ret;
}

/* The element's PLAYING and PAUSED to a managed source, which the bin's
 * state change skipped; GST_STATE_VOID_PENDING: the element's target. */
static void
manage_source_state (GstPpdSrc * self, GstState state)
{
  g_mutex_lock (&self->source_lock);
  if (state == GST_STATE_VOID_PENDING) {
    GST_OBJECT_LOCK (self);
    state = GST_STATE_TARGET (self);
    GST_OBJECT_UNLOCK (self);
  }
  g_mutex_lock (&self->lock);
  GstElement *dec = self->child ? (GstElement *) gst_object_ref (self->child) : NULL;
  g_mutex_unlock (&self->lock);
  if (dec && gst_element_is_locked_state (dec) && state >= GST_STATE_PAUSED)
    set_managed_state (self, dec, state);
  if (dec)
    gst_object_unref (dec);
  g_mutex_unlock (&self->source_lock);
}

/* Takes source_lock. `dec` is no longer `child`: what it still sends is
 * dropped (inner_chain, inner_event, handle_message). */
static void
remove_source (GstPpdSrc * self, GstElement * dec)
{
  g_mutex_lock (&self->source_lock);
  /* Out of the bin's state changes first (the first source is not managed):
   * a pipeline going back to PLAYING in another thread would start it again
   * between its NULL and its removal. */
  gst_element_set_locked_state (dec, TRUE);
  /* Not a source as it leaves: GstBin would take the element's own SOURCE
   * flag with the last source child, and an EOS the pipeline sends in
   * that moment would find no source to go to (1 in 10 loaded ASan runs
   * of EosDuringAnOutageEndsTheStream). */
  GST_OBJECT_LOCK (dec);
  GST_OBJECT_FLAG_UNSET (dec, GST_ELEMENT_FLAG_SOURCE);
  GST_OBJECT_UNLOCK (dec);
  gst_object_ref (dec);
  gst_bin_remove (GST_BIN (self), dec);  /* unlinks its pads */
  GstPad *peer = gst_pad_get_peer (self->inner);
  if (peer) {
    gst_pad_unlink (peer, self->inner);
    gst_object_unref (peer);
  }
  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SOURCE);
  g_mutex_unlock (&self->source_lock);
  /* Stopped out of the bin and without the lock: its NULL waits for its
   * streaming threads, which a sink downstream may hold (prerolling in a
   * paused pipeline, waiting on the clock), and the bin's state changes,
   * which take each child's state lock, would wait with it; the sink's
   * own state change is what frees them. */
  if (gst_element_set_state (dec, GST_STATE_NULL) == GST_STATE_CHANGE_FAILURE)
    GST_WARNING_OBJECT (self, "%s did not stop", GST_ELEMENT_NAME (dec));
  gst_object_unref (dec);
}

/* Tears down lost sources and builds new ones, off the streaming threads. */
static gpointer
watchdog_loop (gpointer data)
{
  GstPpdSrc *self = GST_PPD_SRC (data);

  g_mutex_lock (&self->lock);
  while (self->state != SOURCE_STOPPING) {
    const gint64 now = g_get_monotonic_time ();
    if (self->source_committed) {
      /* A managed source that went to PAUSED asynchronously waits there for
       * the toplevel bin to take it on to PLAYING, which it does not do for a
       * child out of its state changes: the element does. */
      self->source_committed = FALSE;
      g_mutex_unlock (&self->lock);
      manage_source_state (self, GST_STATE_VOID_PENDING);
      g_mutex_lock (&self->lock);
      continue;
    }
    GST_OBJECT_LOCK (self);
    /* A rebuilt source that has not delivered yet is still connecting. */
    const gdouble timeout = self->rebuilt ? MAX (self->timeout, self->connect_timeout) : self->timeout;
    const gdouble max_delay = self->max_retry_delay;
    const gint max_retries = self->max_retries;
    GST_OBJECT_UNLOCK (self);
    const bool armed = self->live && self->flowing && !self->eos_requested;

    /* Only a playing source is expected to deliver, and only when downstream
     * has taken its last buffer: a sink prerolling in a paused pipeline
     * holds the streaming thread, and a source torn down under it would
     * wait for that thread for ever. */
    GST_OBJECT_LOCK (self);
    const gboolean playing = GST_STATE (self) == GST_STATE_PLAYING;
    GST_OBJECT_UNLOCK (self);
    if (!playing || self->pushing)
      self->last_data_us = now;

    if (self->state == SOURCE_RUNNING && armed && !self->pushing) {
      const bool stalled = now - self->last_data_us > (gint64) (timeout * G_USEC_PER_SEC);
      if (self->lost || stalled) {
        gchar *reason = self->lost && self->lost_reason ? g_strdup (self->lost_reason) :
            g_strdup_printf ("no video for %.1f s", timeout);
        g_clear_pointer (&self->lost_reason, g_free);
        self->lost = FALSE;
        self->state = SOURCE_WAITING;
        const gdouble delay = self->delay;
        self->retry_at_us = now + (gint64) (delay * G_USEC_PER_SEC);
        GstElement *old = self->child;
        self->child = NULL;
        self->linked = FALSE;
        const gint attempt = self->attempts;
        g_mutex_unlock (&self->lock);

        /* One warning an outage; each failed attempt is a message. */
        if (attempt == 0)
          GST_ELEMENT_WARNING (self, RESOURCE, READ,
              ("The video source stopped (%s): reconnecting.", reason), (NULL));
        GST_INFO_OBJECT (self, "source lost (%s) after attempt %d: next in %.1f s", reason,
            attempt, delay);
        gst_element_post_message (GST_ELEMENT (self),
            gst_message_new_element (GST_OBJECT (self), gst_structure_new ("ppd-source-lost",
                    "reason", G_TYPE_STRING, reason, "attempts", G_TYPE_INT, attempt,
                    "retry-in", G_TYPE_DOUBLE, delay, NULL)));
        g_free (reason);
        if (old)
          remove_source (self, old);
        g_mutex_lock (&self->lock);
        continue;
      }
    } else if (self->state == SOURCE_WAITING && !self->eos_requested && now >= self->retry_at_us) {
      if (max_retries >= 0 && self->attempts >= max_retries) {
        self->state = SOURCE_IDLE;
        const gint attempts = self->attempts;
        g_mutex_unlock (&self->lock);
        GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
            ("The video source did not come back after %d attempts.", attempts), (NULL));
        g_mutex_lock (&self->lock);
        continue;
      }
      self->attempts++;
      self->delay = MIN (self->delay * 2, max_delay);
      self->state = SOURCE_RUNNING;
      self->last_data_us = now;  /* the new source has `connect-timeout` to deliver */
      self->rebuilt = TRUE;
      GST_INFO_OBJECT (self, "attempt %d to rebuild the source", self->attempts);
      g_mutex_unlock (&self->lock);
      g_mutex_lock (&self->source_lock);
      /* The state the element is going to, also while it lost its state. */
      GST_OBJECT_LOCK (self);
      const GstState target = GST_STATE_TARGET (self);
      GST_OBJECT_UNLOCK (self);
      GstElement *dec = target >= GST_STATE_PAUSED ? add_source (self, TRUE) : NULL;
      const gboolean started = dec && set_managed_state (self, dec, target) != GST_STATE_CHANGE_FAILURE;
      g_mutex_unlock (&self->source_lock);
      g_mutex_lock (&self->lock);
      if (dec && !started && self->state == SOURCE_RUNNING) {
        self->lost = TRUE;
        g_free (self->lost_reason);
        self->lost_reason = g_strdup ("the source could not be started");
      }
      continue;
    }
    g_cond_wait_until (&self->cond, &self->lock, now + WATCH_PERIOD_US);
  }
  g_mutex_unlock (&self->lock);
  return NULL;
}

/* --- data from the inner source ------------------------------------------ */

static GstFlowReturn
gst_ppd_src_inner_chain (GstPad * pad, GstObject *, GstBuffer * buf)
{
  GstPpdSrc *self = GST_PPD_SRC (gst_pad_get_element_private (pad));

  g_mutex_lock (&self->lock);
  if (!self->child || self->state != SOURCE_RUNNING) {
    /* A source being torn down: its last frames are no reconnection. */
    g_mutex_unlock (&self->lock);
    gst_buffer_unref (buf);
    return GST_FLOW_FLUSHING;
  }
  self->last_data_us = g_get_monotonic_time ();
  const gboolean after_gap = self->rebuilt;
  self->rebuilt = FALSE;
  if (!self->flowing || after_gap) {
    GST_OBJECT_LOCK (self);
    self->delay = self->retry_delay;
    GST_OBJECT_UNLOCK (self);
  }
  self->flowing = TRUE;
  self->attempts = 0;
  if (after_gap)
    self->reconnections++;
  g_mutex_unlock (&self->lock);

  const GstClockTime pts = GST_BUFFER_PTS_IS_VALID (buf) ? GST_BUFFER_PTS (buf) : GST_BUFFER_DTS (buf);
  GstClockTime rt = self->segment.format == GST_FORMAT_TIME && GST_CLOCK_TIME_IS_VALID (pts) ?
      gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;

  if (after_gap && GST_CLOCK_TIME_IS_VALID (self->last_rt)) {
    /* The new source's running time must go on from the old one's. */
    if (GST_CLOCK_TIME_IS_VALID (rt) && rt <= self->last_rt) {
      const GstClockTime shift = self->last_rt - rt + GST_MSECOND;
      GST_INFO_OBJECT (self, "shifting the new source's running time by %" GST_TIME_FORMAT,
          GST_TIME_ARGS (shift));
      self->segment.base += shift;
      rt += shift;
    }
    const GstClockTime resumed = GST_CLOCK_TIME_IS_VALID (rt) ? rt : self->last_rt;
    /* And its stream time, which a new session starts again, too: the
     * drive's stream time goes on by the time without video. */
    const GstClockTime st = GST_CLOCK_TIME_IS_VALID (pts) ?
        gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
    if (GST_CLOCK_TIME_IS_VALID (st) && GST_CLOCK_TIME_IS_VALID (self->last_st)) {
      const gint64 want = (gint64) self->last_st + (gint64) (resumed - self->last_rt);
      const gint64 time = (gint64) self->segment.time + want - (gint64) st;
      if (time >= 0)
        self->segment.time = (guint64) time;
    }
    g_mutex_lock (&self->lock);
    gchar *reason = g_strdup_printf ("the source was rebuilt (reconnection %u)", self->reconnections);
    g_mutex_unlock (&self->lock);
    GST_INFO_OBJECT (self, "video again after a gap of %" GST_TIME_FORMAT,
        GST_TIME_ARGS (resumed - self->last_rt));
    /* The gap first, in the old segment: what ends at it keeps its times. */
    gst_pad_push_event (self->srcpad, gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
            ppd_gap_structure_new (self->last_rt, resumed, reason)));
    gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self),
            ppd_gap_structure_new (self->last_rt, resumed, reason)));
    g_free (reason);
    gst_pad_push_event (self->srcpad, gst_event_new_segment (&self->segment));
    self->segment_pending = FALSE;
    buf = gst_buffer_make_writable (buf);
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);
  } else if (self->segment_pending) {
    gst_pad_push_event (self->srcpad, gst_event_new_segment (&self->segment));
    self->segment_pending = FALSE;
  }
  if (GST_CLOCK_TIME_IS_VALID (rt) && (!GST_CLOCK_TIME_IS_VALID (self->last_rt) || rt > self->last_rt)) {
    self->last_rt = rt;
    self->last_st = GST_CLOCK_TIME_IS_VALID (pts) ?
        gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  }
  g_mutex_lock (&self->lock);
  self->pushing = TRUE;
  g_mutex_unlock (&self->lock);
  const GstFlowReturn ret = gst_pad_push (self->srcpad, buf);
  g_mutex_lock (&self->lock);
  self->pushing = FALSE;
  self->last_data_us = g_get_monotonic_time ();
  g_mutex_unlock (&self->lock);
  return ret;
}

static gboolean
gst_ppd_src_inner_event (GstPad * pad, GstObject *, GstEvent * event)
{
  GstPpdSrc *self = GST_PPD_SRC (gst_pad_get_element_private (pad));

  g_mutex_lock (&self->lock);
  const gboolean stale = !self->child || self->state != SOURCE_RUNNING;
  g_mutex_unlock (&self->lock);
  /* A flush's stop goes where its start went, or downstream would flush
   * every later source's data. */
  if (stale && GST_EVENT_IS_SERIALIZED (event) && GST_EVENT_TYPE (event) != GST_EVENT_FLUSH_STOP) {
    GST_DEBUG_OBJECT (self, "dropping %s from a source being removed", GST_EVENT_TYPE_NAME (event));
    gst_event_unref (event);
    return FALSE;
  }

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_STREAM_START:
      /* One stream downstream, however many sources. */
      if (self->have_stream_start) {
        gst_event_unref (event);
        return TRUE;
      }
      self->have_stream_start = TRUE;
      break;
    case GST_EVENT_SEGMENT:{
      gst_event_copy_segment (event, &self->segment);
      g_mutex_lock (&self->lock);
      const gboolean rebuilt = self->rebuilt;
      g_mutex_unlock (&self->lock);
      if (rebuilt) {
        /* Sent with the first buffer, once it is known whether the running
         * time needs shifting. */
        self->segment_pending = TRUE;
        gst_event_unref (event);
        return TRUE;
      }
      break;
    }
    case GST_EVENT_EOS:{
      g_mutex_lock (&self->lock);
      const gboolean pass = self->eos_requested || !self->live || !self->flowing;
      if (!pass && self->state == SOURCE_RUNNING && !self->lost) {
        self->lost = TRUE;
        g_free (self->lost_reason);
        self->lost_reason = g_strdup ("the stream ended");
        g_cond_signal (&self->cond);
      }
      g_mutex_unlock (&self->lock);
      if (!pass) {
        GST_INFO_OBJECT (self, "end of a live stream: reconnecting");
        gst_event_unref (event);
        return TRUE;
      }
      break;
    }
    case GST_EVENT_FLUSH_STOP:
      self->last_rt = self->last_st = GST_CLOCK_TIME_NONE;
      break;
    default:
      break;
  }
  return gst_pad_push_event (self->srcpad, event);
}

static gboolean
gst_ppd_src_inner_query (GstPad * pad, GstObject *, GstQuery * query)
{
  GstPpdSrc *self = GST_PPD_SRC (gst_pad_get_element_private (pad));
  if (gst_pad_peer_query (self->srcpad, query))
    return TRUE;
  if (GST_QUERY_TYPE (query) == GST_QUERY_CAPS) {
    /* Nothing downstream yet: our template. */
    GstCaps *filter = NULL, *caps = gst_pad_get_pad_template_caps (pad);
    gst_query_parse_caps (query, &filter);
    if (filter) {
      GstCaps *both = gst_caps_intersect_full (filter, caps, GST_CAPS_INTERSECT_FIRST);
      gst_caps_unref (caps);
      caps = both;
    }
    gst_query_set_caps_result (query, caps);
    gst_caps_unref (caps);
    return TRUE;
  }
  return FALSE;
}

/* --- the outer pad ---------------------------------------------------- */

static gboolean
gst_ppd_src_src_query (GstPad * pad, GstObject * parent, GstQuery * query)
{
  GstPpdSrc *self = GST_PPD_SRC (parent);

  if (GST_QUERY_TYPE (query) == GST_QUERY_URI) {
    GST_OBJECT_LOCK (self);
    gst_query_set_uri (query, self->uri);
    GST_OBJECT_UNLOCK (self);
    return TRUE;
  }
  g_mutex_lock (&self->lock);
  const gboolean linked = self->linked, live = self->live;
  g_mutex_unlock (&self->lock);
  if (linked && gst_pad_peer_query (self->inner, query))
    return TRUE;
  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_LATENCY:
      /* In a gap: still the live source it was. */
      GST_OBJECT_LOCK (self);
      gst_query_set_latency (query, live, (GstClockTime) self->latency * GST_MSECOND,
          GST_CLOCK_TIME_NONE);
      GST_OBJECT_UNLOCK (self);
      return TRUE;
    case GST_QUERY_CAPS:
      return gst_pad_query_default (pad, parent, query);
    default:
      return FALSE;
  }
}

static gboolean
gst_ppd_src_src_event (GstPad *, GstObject * parent, GstEvent * event)
{
  GstPpdSrc *self = GST_PPD_SRC (parent);
  g_mutex_lock (&self->lock);
  const gboolean linked = self->linked;
  g_mutex_unlock (&self->lock);
  if (linked)
    return gst_pad_push_event (self->inner, event);
  /* In a gap nothing upstream hears it. */
  const gboolean harmless = GST_EVENT_TYPE (event) == GST_EVENT_QOS
      || GST_EVENT_TYPE (event) == GST_EVENT_RECONFIGURE || GST_EVENT_TYPE (event) == GST_EVENT_LATENCY;
  gst_event_unref (event);
  return harmless;
}

/* EOS from the application: through the source when there is one, else
 * straight out (in a gap). */
static gboolean
gst_ppd_src_send_event (GstElement * element, GstEvent * event)
{
  GstPpdSrc *self = GST_PPD_SRC (element);
  if (GST_EVENT_TYPE (event) != GST_EVENT_EOS)
    return GST_ELEMENT_CLASS (gst_ppd_src_parent_class)->send_event (element, event);
  g_mutex_lock (&self->lock);
  self->eos_requested = TRUE;
  const gboolean through = self->linked && self->state == SOURCE_RUNNING;
  g_cond_signal (&self->cond);
  g_mutex_unlock (&self->lock);
  GST_INFO_OBJECT (self, "EOS requested (%s)", through ? "through the source" : "in a gap");
  if (through)
    return GST_ELEMENT_CLASS (gst_ppd_src_parent_class)->send_event (element, event);
  return gst_pad_push_event (self->srcpad, event);
}

/* TRUE when `msg` comes from (inside) a child whose state the element
 * sets itself. */
static gboolean
from_managed_source (GstPpdSrc * self, GstMessage * msg)
{
  GstObject *o = GST_MESSAGE_SRC (msg) ? (GstObject *) gst_object_ref (GST_MESSAGE_SRC (msg)) : NULL;
  while (o) {
    GstObject *parent = gst_object_get_parent (o);
    if (parent == GST_OBJECT (self)) {
      gst_object_unref (parent);
      const gboolean managed = GST_IS_ELEMENT (o) && gst_element_is_locked_state (GST_ELEMENT (o));
      gst_object_unref (o);
      return managed;
    }
    gst_object_unref (o);
    o = parent;
  }
  return FALSE;
}

/* Errors of a live source that has delivered are a lost camera, not the
 * end: the watchdog rebuilds it. */
static void
gst_ppd_src_handle_message (GstBin * bin, GstMessage * msg)
{
  GstPpdSrc *self = GST_PPD_SRC (bin);
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ASYNC_START
      || GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ASYNC_DONE) {
    /* A managed source's: the bin never waits for it. */
    if (from_managed_source (self, msg)) {
      if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ASYNC_DONE) {
        g_mutex_lock (&self->lock);
        self->source_committed = TRUE;
        g_cond_signal (&self->cond);
        g_mutex_unlock (&self->lock);
      }
      GST_DEBUG_OBJECT (self, "dropping %s from %s", GST_MESSAGE_TYPE_NAME (msg),
          GST_MESSAGE_SRC_NAME (msg));
      gst_message_unref (msg);
      return;
    }
  }
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    g_mutex_lock (&self->lock);
    const gboolean from_source = self->child
        && gst_object_has_as_ancestor (GST_MESSAGE_SRC (msg), GST_OBJECT (self->child));
    const gboolean from_us = GST_MESSAGE_SRC (msg) == GST_OBJECT (self);
    const gboolean armed = self->live && self->flowing && !self->eos_requested;
    gboolean swallow = FALSE;
    /* The bin holds no other child: an error from neither is a removed
     * source's, in its teardown. */
    if (!from_us && (armed || !from_source)) {
      /* An old source's last words, or the current one failing. */
      swallow = TRUE;
      if (from_source && self->state == SOURCE_RUNNING && !self->lost) {
        GError *err = NULL;
        gst_message_parse_error (msg, &err, NULL);
        self->lost = TRUE;
        g_free (self->lost_reason);
        self->lost_reason = g_strdup (err ? err->message : "an error");
        g_clear_error (&err);
        g_cond_signal (&self->cond);
      }
    }
    g_mutex_unlock (&self->lock);
    if (swallow) {
      GST_INFO_OBJECT (self, "error from %s: the source will be rebuilt",
          GST_MESSAGE_SRC_NAME (msg));
      gst_message_unref (msg);
      return;
    }
  }
  GST_BIN_CLASS (gst_ppd_src_parent_class)->handle_message (bin, msg);
}

static void
stop_watchdog (GstPpdSrc * self)
{
  g_mutex_lock (&self->lock);
  self->state = SOURCE_STOPPING;
  g_cond_signal (&self->cond);
  g_mutex_unlock (&self->lock);
  if (self->watchdog)
    g_thread_join (self->watchdog);
  self->watchdog = NULL;
}

/* The watchdog stopped, the source out of the bin. */
static void
stop_source (GstPpdSrc * self)
{
  stop_watchdog (self);
  g_mutex_lock (&self->lock);
  GstElement *old = self->child;
  self->child = NULL;
  self->linked = FALSE;
  self->state = SOURCE_IDLE;
  g_mutex_unlock (&self->lock);
  if (old)
    remove_source (self, old);
  gst_pad_set_active (self->inner, FALSE);
}

static GstStateChangeReturn
gst_ppd_src_change_state (GstElement * element, GstStateChange transition)
{
  GstPpdSrc *self = GST_PPD_SRC (element);

  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:{
      GST_OBJECT_LOCK (self);
      const gboolean have_uri = self->uri && gst_uri_is_valid (self->uri);
      GST_OBJECT_UNLOCK (self);
      if (!have_uri) {
        GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND, ("No valid URI set."),
            ("the uri property must be a URI (file:///..., rtsp://...)"));
        return GST_STATE_CHANGE_FAILURE;
      }
      break;
    }
    case GST_STATE_CHANGE_READY_TO_PAUSED:{
      GST_OBJECT_LOCK (self);
      const gboolean rtsp = g_str_has_prefix (self->uri, "rtsp");
      const gdouble delay = self->retry_delay;
      GST_OBJECT_UNLOCK (self);
      g_mutex_lock (&self->lock);
      self->state = SOURCE_RUNNING;
      self->live = rtsp;
      self->flowing = self->eos_requested = self->lost = self->rebuilt = self->pushing = FALSE;
      self->delay = delay;
      self->attempts = 0;
      self->reconnections = 0;
      self->last_data_us = g_get_monotonic_time ();
      g_mutex_unlock (&self->lock);
      self->have_stream_start = self->segment_pending = FALSE;
      gst_segment_init (&self->segment, GST_FORMAT_UNDEFINED);
      self->last_rt = self->last_st = GST_CLOCK_TIME_NONE;
      gst_pad_set_active (self->inner, TRUE);
      if (!add_source (self, FALSE)) {
        GST_ELEMENT_ERROR (self, CORE, MISSING_PLUGIN, ("uridecodebin is missing."), (NULL));
        return GST_STATE_CHANGE_FAILURE;
      }
      self->watchdog = g_thread_new ("ppdsrc-watchdog", watchdog_loop, self);
      break;
    }
    case GST_STATE_CHANGE_PLAYING_TO_PAUSED:
      manage_source_state (self, GST_STATE_PAUSED);
      break;
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      stop_watchdog (self);
      break;
    default:
      break;
  }

  GstStateChangeReturn ret =
      GST_ELEMENT_CLASS (gst_ppd_src_parent_class)->change_state (element, transition);

  /* A start that failed is undone here: no PAUSED_TO_READY will come. */
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED && ret == GST_STATE_CHANGE_FAILURE)
    stop_source (self);

  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      if (ret == GST_STATE_CHANGE_NO_PREROLL) {
        g_mutex_lock (&self->lock);
        self->live = TRUE;
        g_mutex_unlock (&self->lock);
      }
      break;
    case GST_STATE_CHANGE_PLAYING_TO_PAUSED:{
      /* Live also without a source (in an outage, or with a managed one the
       * bin did not ask): else the sinks would wait in PAUSED for a frame
       * that only comes in PLAYING. */
      g_mutex_lock (&self->lock);
      const gboolean live = self->live;
      g_mutex_unlock (&self->lock);
      if (live && ret != GST_STATE_CHANGE_FAILURE)
        ret = GST_STATE_CHANGE_NO_PREROLL;
      break;
    }
    case GST_STATE_CHANGE_PAUSED_TO_PLAYING:
      /* GstBin answers for a managed source with its last return, NO_PREROLL
       * when it went to PAUSED; given back here, it would make the pipeline
       * stop waiting for the sinks that a pause sent to preroll, and they
       * would wait in PAUSED for ever. A live source plays without ado. */
      if (ret == GST_STATE_CHANGE_NO_PREROLL)
        ret = GST_STATE_CHANGE_SUCCESS;
      if (ret != GST_STATE_CHANGE_FAILURE)
        manage_source_state (self, GST_STATE_PLAYING);
      break;
    case GST_STATE_CHANGE_PAUSED_TO_READY:
      stop_source (self);
      break;
    default:
      break;
  }
  return ret;
}

static void
gst_ppd_src_finalize (GObject * object)
{
  GstPpdSrc *self = GST_PPD_SRC (object);
  ppd_properties_free (self);
  g_free (self->lost_reason);
  gst_object_unref (self->inner);
  g_mutex_clear (&self->lock);
  g_mutex_clear (&self->source_lock);
  g_cond_clear (&self->cond);
  G_OBJECT_CLASS (gst_ppd_src_parent_class)->finalize (object);
}

static void
gst_ppd_src_class_init (GstPpdSrcClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBinClass *bin_class = GST_BIN_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_PLAYING);
  gobject_class->finalize = gst_ppd_src_finalize;

  ppd_element_class_describe (element_class, "ppd reconnecting source", "Source/Video/Network",
      "Decodes the video of a URI and rebuilds the source when a live camera "
      "goes away, marking the gap with a ppd-gap event",
      NULL, &src_template);

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_ppd_src_change_state);
  element_class->send_event = GST_DEBUG_FUNCPTR (gst_ppd_src_send_event);
  bin_class->handle_message = GST_DEBUG_FUNCPTR (gst_ppd_src_handle_message);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_src_debug, "ppdsrc", 0, "ppd reconnecting source");
}

static void
gst_ppd_src_init (GstPpdSrc * self)
{
  ppd_properties_init (self);
  g_mutex_init (&self->lock);
  g_mutex_init (&self->source_lock);
  g_cond_init (&self->cond);
  self->state = SOURCE_IDLE;
  self->last_rt = self->last_st = GST_CLOCK_TIME_NONE;
  gst_segment_init (&self->segment, GST_FORMAT_UNDEFINED);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_query_function (self->srcpad, GST_DEBUG_FUNCPTR (gst_ppd_src_src_query));
  gst_pad_set_event_function (self->srcpad, GST_DEBUG_FUNCPTR (gst_ppd_src_src_event));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->inner = gst_pad_new_from_static_template (&inner_template, "inner");
  gst_object_ref_sink (self->inner);
  gst_pad_set_element_private (self->inner, self);
  gst_pad_set_chain_function (self->inner, GST_DEBUG_FUNCPTR (gst_ppd_src_inner_chain));
  gst_pad_set_event_function (self->inner, GST_DEBUG_FUNCPTR (gst_ppd_src_inner_event));
  gst_pad_set_query_function (self->inner, GST_DEBUG_FUNCPTR (gst_ppd_src_inner_query));

  GST_OBJECT_FLAG_SET (self, GST_ELEMENT_FLAG_SOURCE);
}
