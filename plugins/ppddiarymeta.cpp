/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppddiarymeta.h"

#include "ppdgap.h"

#include "ppd/json.hpp"

namespace diary = ppd::diary;

gint64
ppd_diary_ns (GstClockTime t)
{
  return GST_CLOCK_TIME_IS_VALID (t) ? (gint64) t : diary::kNoTime;
}

/* The metadata library's nick of a value, the vocabulary's public form
 * ("pedestrian", "bus", ...); "none" for a value it does not have. The
 * nicks are static strings of the enum's type. */
static const char *
nick (GType type, gint value)
{
  GEnumClass *klass = (GEnumClass *) g_type_class_ref (type);
  const GEnumValue *v = g_enum_get_value (klass, value);
  const char *name = v ? v->value_nick : "none";
  g_type_class_unref (klass);
  return name;
}

static const char *
class_name (PpdObjectClass c)
{
  return nick (PPD_TYPE_OBJECT_CLASS, c);
}

static const char *
vehicle_name (PpdVehicleType v)
{
  return nick (PPD_TYPE_VEHICLE_TYPE, v);
}

diary::Event
ppd_diary_event (const PpdEvent & p)
{
  diary::Event e;
  e.event_id = p.id;
  const gchar *type = ppd_event_get_event_type_name (&p);
  e.type = type ? type : "";
  e.complete = p.complete;
  e.start_running_ns = ppd_diary_ns (p.start_running_time);
  e.end_running_ns = ppd_diary_ns (p.end_running_time);
  e.start_stream_ns = ppd_diary_ns (p.start_stream_time);
  e.end_stream_ns = ppd_diary_ns (p.end_stream_time);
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

diary::Pose
ppd_diary_pose (const PpdEgoMotionMeta & ego)
{
  diary::Pose p;
  p.x = ego.x;
  p.z = ego.z;
  p.yaw = ego.yaw;
  p.speed = ego.speed;
  p.valid = ego.valid;
  return p;
}

std::vector < diary::TrackObservation >
ppd_diary_tracks (const PpdTracksMeta * tm)
{
  std::vector < diary::TrackObservation > out;
  for (guint i = 0; tm && i < tm->n_tracks; i++) {
    const PpdTrack & t = tm->tracks[i];
    diary::TrackObservation o;
    o.id = t.id;
    o.tentative = t.state == PPD_TRACK_STATE_TENTATIVE;
    o.object_class = class_name (t.object_class);
    o.vehicle_type = vehicle_name (t.vehicle_type);
    o.first_seen_ns = ppd_diary_ns (t.first_seen);
    o.last_seen_ns = ppd_diary_ns (t.last_seen);
    o.world_x = t.world_x;
    o.world_z = t.world_z;
    out.push_back (o);
  }
  return out;
}

gint64
ppd_diary_reference_wall_ns (GstBuffer * buf)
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
  return diary::kNoTime;
}

std::string
ppd_diary_camera_json (GstCaps * caps)
{
  if (!caps || gst_caps_get_size (caps) == 0)
    return "{}";
  const GstStructure *s = gst_caps_get_structure (caps, 0);
  gint w = 0, h = 0, fn = 0, fd = 1;
  gst_structure_get_int (s, "width", &w);
  gst_structure_get_int (s, "height", &h);
  gst_structure_get_fraction (s, "framerate", &fn, &fd);
  gchar *text = gst_caps_to_string (caps);
  ppd::Json j = ppd::Json::object ();
  j["width"] = w;
  j["height"] = h;
  j["framerate"] = fd ? (double) fn / fd : 0.0;
  j["caps"] = text;
  g_free (text);
  return j.dump ();
}

std::string
ppd_diary_source_uri (GstPad * sinkpad, const std::string & tag_uri)
{
  GstQuery *q = gst_query_new_uri ();
  gchar *uri = NULL;
  if (gst_pad_peer_query (sinkpad, q))
    gst_query_parse_uri (q, &uri);
  gst_query_unref (q);
  const std::string out = uri && *uri ? uri : tag_uri;
  g_free (uri);
  return out;
}

gboolean
ppd_diary_clip_structure (const GstStructure * s, guint64 * event_id, diary::Clip * clip)
{
  if (!s || !gst_structure_has_name (s, "ppd-clip"))
    return FALSE;
  guint64 id = 0, start = GST_CLOCK_TIME_NONE, end = GST_CLOCK_TIME_NONE;
  gst_structure_get_uint64 (s, "event-id", &id);
  gst_structure_get_uint64 (s, "stream-start", &start);
  gst_structure_get_uint64 (s, "stream-end", &end);
  const gchar *location = gst_structure_get_string (s, "location");
  *event_id = id;
  *clip = {location ? location : "", ppd_diary_ns (start), ppd_diary_ns (end)};
  return TRUE;
}

gboolean
ppd_diary_gap_event (GstEvent * event, diary::Gap * gap)
{
  GstClockTime lost, resumed;
  if (!ppd_gap_event_parse (event, &lost, &resumed))
    return FALSE;
  gap->start_running_ns = ppd_diary_ns (lost);
  gap->end_running_ns = ppd_diary_ns (resumed);
  const gchar *reason = gst_structure_get_string (gst_event_get_structure (event), "reason");
  gap->reason = reason ? reason : "";
  return TRUE;
}

gboolean
ppd_diary_location_tag (GstEvent * event, std::string * location)
{
  if (GST_EVENT_TYPE (event) != GST_EVENT_TAG)
    return FALSE;
  GstTagList *tags = NULL;
  gchar *loc = NULL;
  gst_event_parse_tag (event, &tags);
  const gboolean found = tags && gst_tag_list_get_string (tags, GST_TAG_LOCATION, &loc) && loc;
  if (found)
    *location = loc;
  g_free (loc);
  return found;
}

diary::DriveInfo
ppd_diary_drive_info (GstPad * sinkpad, const std::string & tag_uri, const std::string & vehicle,
    const std::string & driver)
{
  diary::DriveInfo info;
  info.source_uri = ppd_diary_source_uri (sinkpad, tag_uri);
  GstCaps *caps = gst_pad_get_current_caps (sinkpad);
  info.camera_json = ppd_diary_camera_json (caps);
  if (caps)
    gst_caps_unref (caps);
  info.vehicle = vehicle;
  if (!driver.empty ())
    info.driver = driver;
  return info;
}
