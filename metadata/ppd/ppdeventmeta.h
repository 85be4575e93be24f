/* PpdEventMeta: driving events recognised or updated at one frame.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>
#include <ppd/ppdmetatypes.h>

G_BEGIN_DECLS

#define PPD_EVENT_META_API_TYPE (ppd_event_meta_api_get_type ())
#define PPD_EVENT_META_INFO (ppd_event_meta_get_info ())

/**
 * PPD_EVENT_MAX_ACTORS:
 *
 * How many actor tracks one event can name.
 */
#define PPD_EVENT_MAX_ACTORS 4

/**
 * PpdEvent:
 * @id: identity of the event within the drive; an update of an event keeps its id
 * @event_type: #GQuark of the event's name ("overtake", "sudden-stop", or one a user taught)
 * @complete: %FALSE while the event may still grow, %TRUE once its interval is final
 * @start_running_time: running time of the first frame of the event
 * @end_running_time: running time of the last frame of the event
 * @start_stream_time: stream time of the first frame (position in a file)
 * @end_stream_time: stream time of the last frame
 * @confidence: P(event | video), 0 to 1
 * @n_actors: how many of @actors are set
 * @actors: (array fixed-size=4): track ids of the objects taking part, see #PpdTrack
 * @cause: class of what caused the event, %PPD_OBJECT_CLASS_NONE when the ego car alone did
 * @mean_speed: mean ego speed over the interval, m/s
 * @distance: distance the ego car travelled during the interval, metres
 * @start_x: ego x at the start, drive frame, metres
 * @start_z: ego z at the start, drive frame, metres
 * @end_x: ego x at the end, drive frame, metres
 * @end_z: ego z at the end, drive frame, metres
 * @stop_distance: for stops, distance from the start of braking to standstill, metres; else 0
 * @peak_deceleration: largest deceleration in the interval, m/s² (positive)
 *
 * One driving event with its context (paper Figure 1). Times are
 * %GST_CLOCK_TIME_NONE when unknown.
 */
typedef struct {
  guint64 id;
  GQuark event_type;
  gboolean complete;
  GstClockTime start_running_time;
  GstClockTime end_running_time;
  GstClockTime start_stream_time;
  GstClockTime end_stream_time;
  gdouble confidence;
  guint n_actors;
  guint64 actors[PPD_EVENT_MAX_ACTORS];
  PpdObjectClass cause;
  gdouble mean_speed;
  gdouble distance;
  gdouble start_x;
  gdouble start_z;
  gdouble end_x;
  gdouble end_z;
  gdouble stop_distance;
  gdouble peak_deceleration;
} PpdEvent;

typedef struct _PpdEventMeta PpdEventMeta;

/**
 * PpdEventMeta:
 * @meta: parent #GstMeta
 * @n_events: number of events
 * @events: (array length=n_events): the events
 *
 * Events recognised or updated at this frame, attached by ppdevents. No tags:
 * nothing in it depends on the frame's format or size.
 */
struct _PpdEventMeta {
  GstMeta meta;

  guint n_events;
  PpdEvent *events;

  /*< private >*/
  guint capacity;
};

GType ppd_event_meta_api_get_type (void);
const GstMetaInfo *ppd_event_meta_get_info (void);

PpdEventMeta *ppd_buffer_add_event_meta (GstBuffer *buffer);
PpdEventMeta *ppd_buffer_get_event_meta (GstBuffer *buffer);

void ppd_event_init (PpdEvent *event);
PpdEvent *ppd_event_meta_add_event (PpdEventMeta *meta, const PpdEvent *event);
guint ppd_event_meta_get_n_events (const PpdEventMeta *meta);
PpdEvent *ppd_event_meta_get_event (PpdEventMeta *meta, guint index);

const gchar *ppd_event_get_event_type_name (const PpdEvent *event);
void ppd_event_set_event_type_name (PpdEvent *event, const gchar *name);
guint64 ppd_event_get_actor (const PpdEvent *event, guint index);
gboolean ppd_event_add_actor (PpdEvent *event, guint64 track_id);

/* The `ppd-event` structure of ppdevents' messages and end-of-stream events. */
#define PPD_EVENT_NAME "ppd-event"

gboolean ppd_event_from_structure (const GstStructure *structure, PpdEvent *event);
GstStructure *ppd_event_to_structure (const PpdEvent *event);

G_END_DECLS
