/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdmqtt
 * @title: ppdmqtt
 *
 * Publishes the diary's events on an MQTT broker, as a fleet's server or
 * Home Assistant reads them, and passes every buffer through untouched. It
 * sits anywhere after ppdevents, so one line of gst-launch gets it (a sink
 * would need a tee and a queue); the stream never waits for the network:
 * messages go to an outbox that libmosquitto's own thread empties, one at
 * a time, in order, at QoS 1 (docs/fleet.md).
 *
 * Topics, with `P` the topic-prefix and `V` the vehicle:
 * - `P/V/events`: each event once it is complete, the event's record of
 *   docs/metadata.md with `vehicle`, `drive` (an id for this run) and
 *   `seq` (the message's number, to drop a repeat after a reconnection);
 * - `P/V/drive`: `{"state": "start"}` at the first buffer and
 *   `{"state": "end", "events": N, "seconds": S}` at end of stream;
 * - `P/V/status`: `online`, retained, while connected; `offline`,
 *   retained, when the element stops or (the client's will) when the
 *   connection is lost.
 *
 * A broker that is down or unreachable is a warning, not an error: the
 * messages wait in the outbox (in memory, or in `spool-location` so that
 * they survive the process) and go out in order when it is back. The
 * element posts a `ppd-mqtt` element message with `connected` (boolean)
 * and `queued` (messages waiting) whenever the connection comes or goes.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! ppdodometry ! ppddetect ! ppdtrack ! \
 *     ppdevents ! ppdmqtt host=broker.lan vehicle=van-7 spool-location=/var/lib/ppd/van-7.outbox ! \
 *     ppddiarysink location=diary.db
 * ]| records the diary and sends each event to broker.lan as `ppd/van-7/events`.
 */
#include "gstppdmqtt.h"
#include "ppdelement.h"
#include "ppdproperties.h"
#include "ppdvehicle.h"

#include "ppd/fleet/mqtt_publisher.hpp"
#include "ppd/fleet/outbox.hpp"
#include "ppd/json.hpp"

#include <ppd/ppdmeta.h>

#include <memory>
#include <mutex>
#include <set>
#include <string>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_mqtt_debug);
#define GST_CAT_DEFAULT gst_ppd_mqtt_debug

namespace fleet = ppd::fleet;

#define DEFAULT_HOST "localhost"
#define DEFAULT_PORT 1883
#define DEFAULT_TOPIC_PREFIX "ppd"
#define DEFAULT_QOS 1
#define DEFAULT_KEEPALIVE 30
#define DEFAULT_MAX_QUEUE 100000
#define DEFAULT_FLUSH_TIMEOUT 5000

/* What exists between start and stop. */
struct MqttState {
  std::unique_ptr<fleet::Outbox> outbox;
  std::unique_ptr<fleet::MqttPublisher> publisher;
  std::string vehicle, events_topic, drive_topic, drive_id;
  std::set<guint64> published;  /* event ids already sent (complete) */
  bool drive_started = false, drive_ended = false;
  guint64 events = 0;
  GstClockTime first_pts = GST_CLOCK_TIME_NONE, last_pts = GST_CLOCK_TIME_NONE;
  bool warned_offline = false;
};

struct _GstPpdMqtt {
  GstBaseTransform parent;

  gchar *host, *vehicle, *topic_prefix, *username, *password;
  gchar *tls_ca_file, *tls_cert_file, *tls_key_file, *spool_location;
  guint port, qos, keepalive, max_queue, flush_timeout;

  MqttState *state;
};

enum {
  PROP_0, PROP_HOST, PROP_PORT, PROP_VEHICLE, PROP_TOPIC_PREFIX, PROP_USERNAME, PROP_PASSWORD,
  PROP_TLS_CA_FILE, PROP_TLS_CERT_FILE, PROP_TLS_KEY_FILE, PROP_SPOOL_LOCATION, PROP_QOS,
  PROP_KEEPALIVE, PROP_MAX_QUEUE, PROP_FLUSH_TIMEOUT,
};

G_DEFINE_TYPE (GstPpdMqtt, gst_ppd_mqtt, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE (ppdmqtt, "ppdmqtt", GST_RANK_NONE, GST_TYPE_PPD_MQTT);

PPD_FILTER_PAD_TEMPLATES ("ANY");

static std::string
str (const gchar * s)
{
  return s ? s : "";
}

/* A topic level may not hold the wildcards or the separator. */
static bool
topic_level_ok (const std::string & s)
{
  return !s.empty () && s.find_first_of ("+#/") == std::string::npos;
}

/* On libmosquitto's thread: tell the application, and warn once a loss. */
static void
post_state (GstPpdMqtt * self, bool connected, const std::string & why)
{
  MqttState *st = self->state;
  const guint64 queued = st && st->outbox ? st->outbox->size () : 0;
  if (connected) {
    GST_INFO_OBJECT (self, "connected to the broker, %" G_GUINT64_FORMAT " messages to send", queued);
    if (st) st->warned_offline = false;
  } else if (st && !st->warned_offline) {
    st->warned_offline = true;
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE, ("The MQTT broker cannot be reached: events wait in the outbox."),
        ("%s; %" G_GUINT64_FORMAT " messages queued", why.c_str (), queued));
  }
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self),
          gst_structure_new ("ppd-mqtt", "connected", G_TYPE_BOOLEAN, connected, "queued", G_TYPE_UINT64,
              queued, NULL)));
}

static gboolean
gst_ppd_mqtt_start (GstBaseTransform * trans)
{
  GstPpdMqtt *self = GST_PPD_MQTT (trans);
  fleet::MqttSettings settings;
  std::string vehicle, prefix, spool;
  guint max_queue;

  GST_OBJECT_LOCK (self);
  settings.host = str (self->host);
  settings.port = int (self->port);
  settings.username = str (self->username);
  settings.password = str (self->password);
  settings.ca_file = str (self->tls_ca_file);
  settings.cert_file = str (self->tls_cert_file);
  settings.key_file = str (self->tls_key_file);
  settings.keepalive = int (self->keepalive);
  settings.qos = int (self->qos);
  vehicle = ppd_vehicle_name (self->vehicle);
  prefix = str (self->topic_prefix);
  spool = str (self->spool_location);
  max_queue = self->max_queue;
  GST_OBJECT_UNLOCK (self);

  if (!topic_level_ok (vehicle) || prefix.find_first_of ("+#") != std::string::npos || prefix.empty ()) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid MQTT topic for vehicle \"%s\".", vehicle.c_str ()),
        ("the vehicle may not be empty or hold '/', '+' or '#'; the topic-prefix may not hold '+' or '#'"));
    return FALSE;
  }
  auto st = std::make_unique<MqttState> ();
  st->vehicle = vehicle;
  const std::string base = prefix + "/" + vehicle + "/";
  st->events_topic = base + "events";
  st->drive_topic = base + "drive";
  settings.status_topic = base + "status";
  gchar *uuid = g_uuid_string_random ();
  st->drive_id = uuid;
  g_free (uuid);
  try {
    st->outbox = std::make_unique<fleet::Outbox> (spool, max_queue);
  } catch (const fleet::OutboxError & e) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE, ("Could not open the MQTT outbox."), ("%s", e.what ()));
    return FALSE;
  }
  if (st->outbox->size () > 0)
    GST_INFO_OBJECT (self, "%zu messages from an earlier run still to send", st->outbox->size ());
  self->state = st.release ();
  try {
    self->state->publisher = std::make_unique<fleet::MqttPublisher> (settings, *self->state->outbox,
        [self] (bool connected, const std::string & why) { post_state (self, connected, why); });
  } catch (const fleet::MqttError & e) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Could not set up the MQTT client."), ("%s", e.what ()));
    delete self->state;
    self->state = NULL;
    return FALSE;
  }
  return TRUE;
}

static void
queue_message (GstPpdMqtt * self, const std::string & topic, ppd::Json payload)
{
  MqttState *st = self->state;
  try {
    st->outbox->push (topic, payload.dump ());
  } catch (const fleet::OutboxError & e) {
    /* The message still went to memory; its journal line did not. */
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE, ("Could not write the MQTT outbox spool."), ("%s", e.what ()));
  }
  st->publisher->wake ();
}

static ppd::Json
drive_message (const MqttState * st, const char *state)
{
  ppd::Json j = ppd::Json::object ();
  j["state"] = state;
  j["drive"] = st->drive_id;
  GDateTime *now = g_date_time_new_now_utc ();
  gchar *text = g_date_time_format_iso8601 (now);
  j["wall_time"] = text;
  g_free (text);
  g_date_time_unref (now);
  return j;
}

static void
end_drive (GstPpdMqtt * self)
{
  MqttState *st = self->state;
  if (!st || !st->drive_started || st->drive_ended)
    return;
  st->drive_ended = true;
  ppd::Json j = drive_message (st, "end");
  j["events"] = (unsigned long long) st->events;
  j["seconds"] = GST_CLOCK_TIME_IS_VALID (st->first_pts) && GST_CLOCK_TIME_IS_VALID (st->last_pts)
      ? double (st->last_pts - st->first_pts) / GST_SECOND : 0.0;
  queue_message (self, st->drive_topic, std::move (j));
}

/* An event once it is complete (a growing one is sent once, when final:
 * what a driver and a fleet's report count), as its record of
 * docs/metadata.md with the car, the drive and the message's number. */
static void
publish_event (GstPpdMqtt * self, const PpdEvent & e)
{
  MqttState *st = self->state;
  if (!e.complete || !st->published.insert (e.id).second)
    return;
  gchar *record = ppd_event_to_json (&e);
  ppd::Json fields;
  try {
    fields = ppd::Json::parse (record);
  } catch (const ppd::JsonError &) {
    g_free (record);
    return;
  }
  g_free (record);
  ppd::Json msg = ppd::Json::object ();
  msg["vehicle"] = st->vehicle;
  msg["drive"] = st->drive_id;
  msg["seq"] = (unsigned long long) st->outbox->nextSeq ();
  for (auto & [key, value] : fields.asObject ())
    msg[key] = value;
  st->events++;
  queue_message (self, st->events_topic, std::move (msg));
}

static GstFlowReturn
gst_ppd_mqtt_transform_ip (GstBaseTransform * trans, GstBuffer * buf)
{
  GstPpdMqtt *self = GST_PPD_MQTT (trans);
  MqttState *st = self->state;

  if (GST_BUFFER_PTS_IS_VALID (buf)) {
    if (!GST_CLOCK_TIME_IS_VALID (st->first_pts))
      st->first_pts = GST_BUFFER_PTS (buf);
    st->last_pts = GST_BUFFER_PTS (buf);
  }
  if (!st->drive_started) {
    st->drive_started = true;
    queue_message (self, st->drive_topic, drive_message (st, "start"));
  }
  PpdEventMeta *em = ppd_buffer_get_event_meta (buf);
  for (guint i = 0; em && i < em->n_events; i++)
    publish_event (self, em->events[i]);
  return GST_FLOW_OK;
}

static gboolean
gst_ppd_mqtt_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstPpdMqtt *self = GST_PPD_MQTT (trans);
  /* ppdevents sends what it recognises at EOS as custom events: no buffer
   * is left to carry them. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM && self->state) {
    PpdEvent e;
    if (ppd_event_from_structure (gst_event_get_structure (event), &e))
      publish_event (self, e);
  }
  if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && self->state)
    end_drive (self);
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_mqtt_parent_class)->sink_event (trans, event);
}

static gboolean
gst_ppd_mqtt_stop (GstBaseTransform * trans)
{
  GstPpdMqtt *self = GST_PPD_MQTT (trans);
  MqttState *st = self->state;
  if (!st)
    return TRUE;
  end_drive (self);
  GST_OBJECT_LOCK (self);
  const guint timeout = self->flush_timeout;
  GST_OBJECT_UNLOCK (self);
  /* What is left goes now if the broker is there. With a spool it waits
   * on the disk for the next run otherwise; without one, the broker gets
   * flush-timeout to come back (a reconnection takes a second or more). */
  if (st->publisher->connected () || st->outbox->spool ().empty ())
    st->publisher->drain (int (timeout));
  const std::size_t left = st->outbox->size ();
  if (left > 0) {
    if (st->outbox->spool ().empty ())
      GST_ELEMENT_WARNING (self, RESOURCE, WRITE, ("%zu MQTT messages could not be sent and are lost.", left),
          ("the broker was unreachable at stop; spool-location keeps them for the next run"));
    else
      GST_INFO_OBJECT (self, "%zu messages wait in %s", left, st->outbox->spool ().c_str ());
  }
  st->publisher.reset ();
  delete st;
  self->state = NULL;
  return TRUE;
}

#define MQTT(member) PPD_MEMBER (GstPpdMqtt, member)
/* Their nicks are their names. */
static const PpdProperty properties[] = {
  ppd_property_string (PROP_HOST, "host", "host",
      "The MQTT broker's host name or address",
      MQTT (host), DEFAULT_HOST),
  ppd_property_number (PROP_PORT, "port", "port",
      "The broker's port (8883 is the usual one for TLS)",
      MQTT (port), 1, 65535, DEFAULT_PORT),
  ppd_property_string (PROP_VEHICLE, "vehicle", "vehicle",
      "This car's name in the topics (default: the host name); no '/', '+' or '#'",
      MQTT (vehicle), NULL),
  ppd_property_string (PROP_TOPIC_PREFIX, "topic-prefix", "topic-prefix",
      "The topics' first levels",
      MQTT (topic_prefix), DEFAULT_TOPIC_PREFIX),
  ppd_property_string (PROP_USERNAME, "username", "username",
      "User name for the broker (none by default)",
      MQTT (username), NULL),
  ppd_property_string (PROP_PASSWORD, "password", "password",
      "Password for the broker",
      MQTT (password), NULL),
  ppd_property_string (PROP_TLS_CA_FILE, "tls-ca-file", "tls-ca-file",
      "CA certificates (PEM) to verify the broker with; set, the connection is TLS",
      MQTT (tls_ca_file), NULL),
  ppd_property_string (PROP_TLS_CERT_FILE, "tls-cert-file", "tls-cert-file",
      "This client's certificate (PEM)",
      MQTT (tls_cert_file), NULL),
  ppd_property_string (PROP_TLS_KEY_FILE, "tls-key-file", "tls-key-file",
      "This client's private key (PEM)",
      MQTT (tls_key_file), NULL),
  ppd_property_string (PROP_SPOOL_LOCATION, "spool-location", "spool-location",
      "File that keeps the messages not yet acknowledged across runs (default: memory only)",
      MQTT (spool_location), NULL),
  ppd_property_number (PROP_QOS, "qos", "qos",
      "MQTT quality of service of the messages",
      MQTT (qos), 0, 2, DEFAULT_QOS),
  ppd_property_number (PROP_KEEPALIVE, "keepalive", "keepalive",
      "Seconds between keep-alive pings",
      MQTT (keepalive), 5, 3600, DEFAULT_KEEPALIVE),
  ppd_property_number (PROP_MAX_QUEUE, "max-queue", "max-queue",
      "Most messages waiting for the broker; past it the oldest is dropped",
      MQTT (max_queue), 1, G_MAXINT, DEFAULT_MAX_QUEUE),
  ppd_property_number (PROP_FLUSH_TIMEOUT, "flush-timeout", "flush-timeout",
      "Milliseconds the element waits at stop for the broker to take what is queued",
      MQTT (flush_timeout), 0, 600000, DEFAULT_FLUSH_TIMEOUT),
};

static void
gst_ppd_mqtt_class_init (GstPpdMqttClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);

  ppd_element_class_describe (element_class, "ppd MQTT publisher", "Filter/Network",
      "Publishes each driving event on an MQTT broker and passes the buffers through",
      &sink_template, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_mqtt_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_mqtt_stop);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_ppd_mqtt_transform_ip);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_mqtt_sink_event);
  trans_class->passthrough_on_same_caps = TRUE;
  trans_class->transform_ip_on_passthrough = TRUE;

  GST_DEBUG_CATEGORY_INIT (gst_ppd_mqtt_debug, "ppdmqtt", 0, "ppd MQTT publisher");
}

static void
gst_ppd_mqtt_init (GstPpdMqtt * self)
{
  ppd_properties_init (self);
  gst_base_transform_set_passthrough (GST_BASE_TRANSFORM (self), TRUE);
}
