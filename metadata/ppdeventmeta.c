/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdeventmeta
 * @title: PpdEventMeta
 * @short_description: driving events recognised or updated at a frame
 */
#include "ppd/ppdeventmeta.h"
#include "ppd/ppdmeta-enumtypes.h"
#include "ppdmetaprivate.h"

#include <stddef.h>
#include <string.h>

static const PpdRecordLayout events_layout = { sizeof (PpdEvent), -1 };

GType
ppd_event_meta_api_get_type (void)
{
  static GType type = 0;
  static const gchar *tags[] = { NULL };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("PpdEventMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return type;
}

static gboolean
event_meta_transform (GstBuffer * dest, GstMeta * meta, GstBuffer * src,
    GQuark type, gpointer data)
{
  return ppd_record_array_meta_transform (dest, meta, src, type, data,
      PPD_EVENT_META_INFO, &events_layout);
}

/**
 * ppd_event_meta_get_info:
 *
 * Returns: (transfer none): the #GstMetaInfo of #PpdEventMeta
 */
const GstMetaInfo *
ppd_event_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  G_STATIC_ASSERT (offsetof (PpdEventMeta, n_events) ==
      offsetof (PpdRecordArrayMeta, n_items));
  G_STATIC_ASSERT (offsetof (PpdEventMeta, events) ==
      offsetof (PpdRecordArrayMeta, items));
  G_STATIC_ASSERT (offsetof (PpdEventMeta, capacity) ==
      offsetof (PpdRecordArrayMeta, capacity));

  if (g_once_init_enter ((GstMetaInfo **) & info)) {
    const GstMetaInfo *i = gst_meta_register (PPD_EVENT_META_API_TYPE,
        "PpdEventMeta", sizeof (PpdEventMeta), ppd_record_array_meta_init,
        ppd_record_array_meta_free, event_meta_transform);
    g_once_init_leave ((GstMetaInfo **) & info, (GstMetaInfo *) i);
  }
  return info;
}

/**
 * ppd_buffer_add_event_meta:
 * @buffer: a writable #GstBuffer
 *
 * Adds an empty event meta.
 *
 * Returns: (transfer none): the new meta
 */
PpdEventMeta *
ppd_buffer_add_event_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdEventMeta *) gst_buffer_add_meta (buffer, PPD_EVENT_META_INFO,
      NULL);
}

/**
 * ppd_buffer_get_event_meta:
 * @buffer: a #GstBuffer
 *
 * Returns: (transfer none) (nullable): the buffer's event meta, or %NULL
 */
PpdEventMeta *
ppd_buffer_get_event_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdEventMeta *) gst_buffer_get_meta (buffer, PPD_EVENT_META_API_TYPE);
}

/**
 * ppd_event_init:
 * @event: the record to reset
 *
 * Sets every field to zero and the times to %GST_CLOCK_TIME_NONE.
 */
void
ppd_event_init (PpdEvent * event)
{
  g_return_if_fail (event != NULL);
  memset (event, 0, sizeof (*event));
  event->start_running_time = event->end_running_time = GST_CLOCK_TIME_NONE;
  event->start_stream_time = event->end_stream_time = GST_CLOCK_TIME_NONE;
}

/**
 * ppd_event_meta_add_event:
 * @meta: a #PpdEventMeta
 * @event: the event to copy in
 *
 * Returns: (transfer none): the stored copy, valid until the next addition
 */
PpdEvent *
ppd_event_meta_add_event (PpdEventMeta * meta, const PpdEvent * event)
{
  g_return_val_if_fail (meta != NULL && event != NULL, NULL);
  g_return_val_if_fail (event->n_actors <= PPD_EVENT_MAX_ACTORS, NULL);
  return ppd_record_array_meta_append ((GstMeta *) meta, &events_layout, event);
}

/**
 * ppd_event_meta_get_n_events:
 * @meta: a #PpdEventMeta
 *
 * Returns: the number of events
 */
guint
ppd_event_meta_get_n_events (const PpdEventMeta * meta)
{
  g_return_val_if_fail (meta != NULL, 0);
  return meta->n_events;
}

/**
 * ppd_event_meta_get_event:
 * @meta: a #PpdEventMeta
 * @index: from 0 to n_events - 1
 *
 * Returns: (transfer none) (nullable): the event, or %NULL past the end
 */
PpdEvent *
ppd_event_meta_get_event (PpdEventMeta * meta, guint index)
{
  g_return_val_if_fail (meta != NULL, NULL);
  return index < meta->n_events ? &meta->events[index] : NULL;
}

/**
 * ppd_event_get_event_type_name:
 * @event: a #PpdEvent
 *
 * Returns: (nullable): the event's name, for example "overtake"
 */
const gchar *
ppd_event_get_event_type_name (const PpdEvent * event)
{
  g_return_val_if_fail (event != NULL, NULL);
  return g_quark_to_string (event->event_type);
}

/**
 * ppd_event_set_event_type_name:
 * @event: a #PpdEvent
 * @name: (nullable): the event's name
 */
void
ppd_event_set_event_type_name (PpdEvent * event, const gchar * name)
{
  g_return_if_fail (event != NULL);
  event->event_type = name ? g_quark_from_string (name) : 0;
}

/**
 * ppd_event_get_actor:
 * @event: a #PpdEvent
 * @index: from 0 to n_actors - 1
 *
 * Returns: the track id of that actor, or 0 past the end
 */
guint64
ppd_event_get_actor (const PpdEvent * event, guint index)
{
  g_return_val_if_fail (event != NULL, 0);
  return index < event->n_actors ? event->actors[index] : 0;
}

/**
 * ppd_event_add_actor:
 * @event: a #PpdEvent
 * @track_id: the id of a track taking part
 *
 * Returns: %FALSE when the event already names %PPD_EVENT_MAX_ACTORS actors
 */
gboolean
ppd_event_add_actor (PpdEvent * event, guint64 track_id)
{
  g_return_val_if_fail (event != NULL, FALSE);
  if (event->n_actors >= PPD_EVENT_MAX_ACTORS)
    return FALSE;
  event->actors[event->n_actors++] = track_id;
  return TRUE;
}

/**
 * ppd_event_from_structure:
 * @structure: a `ppd-event` structure: ppdevents' element message, or the
 *   custom downstream event it sends at end of stream
 * @event: (out caller-allocates): the event it describes
 *
 * Reads the fields ppdevents writes (`id`, `type`, `start`, `end`,
 * `stream-start`, `stream-end`, `confidence`, `cause`, `mean-speed`,
 * `distance`, `start-x`, `start-z`, `end-x`, `end-z`, `stop-distance`,
 * `peak-deceleration`, `actors`, and `complete`, %TRUE when absent).
 *
 * Returns: %FALSE when @structure is no `ppd-event` or lacks its id or type
 */
gboolean
ppd_event_from_structure (const GstStructure * structure, PpdEvent * event)
{
  const gchar *type, *cause;
  const GValue *actors;
  gboolean complete = TRUE;
  guint i;

  g_return_val_if_fail (structure != NULL && event != NULL, FALSE);
  ppd_event_init (event);
  type = gst_structure_get_string (structure, "type");
  if (!gst_structure_has_name (structure, PPD_EVENT_NAME) || !type
      || !gst_structure_get_uint64 (structure, "id", &event->id))
    return FALSE;
  ppd_event_set_event_type_name (event, type);
  gst_structure_get_boolean (structure, "complete", &complete);
  event->complete = complete;
  gst_structure_get_uint64 (structure, "start", &event->start_running_time);
  gst_structure_get_uint64 (structure, "end", &event->end_running_time);
  gst_structure_get_uint64 (structure, "stream-start", &event->start_stream_time);
  gst_structure_get_uint64 (structure, "stream-end", &event->end_stream_time);
  gst_structure_get_double (structure, "confidence", &event->confidence);
  gst_structure_get_double (structure, "mean-speed", &event->mean_speed);
  gst_structure_get_double (structure, "distance", &event->distance);
  gst_structure_get_double (structure, "start-x", &event->start_x);
  gst_structure_get_double (structure, "start-z", &event->start_z);
  gst_structure_get_double (structure, "end-x", &event->end_x);
  gst_structure_get_double (structure, "end-z", &event->end_z);
  gst_structure_get_double (structure, "stop-distance", &event->stop_distance);
  gst_structure_get_double (structure, "peak-deceleration", &event->peak_deceleration);
  cause = gst_structure_get_string (structure, "cause");
  if (cause)
    event->cause = ppd_object_class_from_nick (cause);
  actors = gst_structure_get_value (structure, "actors");
  if (actors && GST_VALUE_HOLDS_ARRAY (actors)) {
    for (i = 0; i < gst_value_array_get_size (actors); i++) {
      const GValue *a = gst_value_array_get_value (actors, i);
      if (G_VALUE_HOLDS_UINT64 (a))
        ppd_event_add_actor (event, g_value_get_uint64 (a));
    }
  }
  return TRUE;
}

/**
 * ppd_event_to_structure:
 * @event: an event
 *
 * The `ppd-event` structure of ppdevents' element messages and of the
 * custom downstream events it sends at end of stream: the fields
 * ppd_event_from_structure() reads; `complete` only when it is %FALSE.
 *
 * Returns: (transfer full): the structure
 */
GstStructure *
ppd_event_to_structure (const PpdEvent * event)
{
  GValue actors = G_VALUE_INIT;
  GstStructure *s;
  guint i;

  g_return_val_if_fail (event != NULL, NULL);
  gst_value_array_init (&actors, event->n_actors);
  for (i = 0; i < event->n_actors; i++) {
    GValue v = G_VALUE_INIT;
    g_value_init (&v, G_TYPE_UINT64);
    g_value_set_uint64 (&v, event->actors[i]);
    gst_value_array_append_and_take_value (&actors, &v);
  }
  s = gst_structure_new (PPD_EVENT_NAME,
      "id", G_TYPE_UINT64, event->id,
      "type", G_TYPE_STRING, ppd_event_get_event_type_name (event),
      "start", G_TYPE_UINT64, event->start_running_time,
      "end", G_TYPE_UINT64, event->end_running_time,
      "stream-start", G_TYPE_UINT64, event->start_stream_time,
      "stream-end", G_TYPE_UINT64, event->end_stream_time,
      "confidence", G_TYPE_DOUBLE, event->confidence,
      "cause", G_TYPE_STRING, ppd_object_class_get_nick (event->cause),
      "mean-speed", G_TYPE_DOUBLE, event->mean_speed,
      "distance", G_TYPE_DOUBLE, event->distance,
      "start-x", G_TYPE_DOUBLE, event->start_x,
      "start-z", G_TYPE_DOUBLE, event->start_z,
      "end-x", G_TYPE_DOUBLE, event->end_x,
      "end-z", G_TYPE_DOUBLE, event->end_z,
      "stop-distance", G_TYPE_DOUBLE, event->stop_distance,
      "peak-deceleration", G_TYPE_DOUBLE, event->peak_deceleration, NULL);
  if (!event->complete)
    gst_structure_set (s, "complete", G_TYPE_BOOLEAN, FALSE, NULL);
  gst_structure_take_value (s, "actors", &actors);
  return s;
}
