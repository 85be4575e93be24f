/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppddiarymeta.h"

#include "ppd/json.hpp"

namespace diary = ppd::diary;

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
ppd_diary_clip_structure (const GstStructure * s, std::vector < guint64 > *event_ids,
    diary::Clip * clip)
{
  PpdClip c;
  if (!ppd_clip_from_structure (s, &c))
    return FALSE;
  event_ids->clear ();
  for (guint i = 0; i < ppd_clip_structure_get_n_event_ids (s); i++)
    event_ids->push_back (ppd_clip_structure_get_event_id (s, i));
  *clip = {c.path ? c.path : "", ppd_diary_ns (c.start_stream_time),
    ppd_diary_ns (c.end_stream_time)};
  return TRUE;
}

gboolean
ppd_diary_gap_event (GstEvent * event, diary::Gap * gap)
{
  GstClockTime lost, resumed;
  const gchar *reason;
  if (!ppd_gap_event_parse (event, &lost, &resumed, &reason))
    return FALSE;
  gap->start_running_ns = ppd_diary_ns (lost);
  gap->end_running_ns = ppd_diary_ns (resumed);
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
