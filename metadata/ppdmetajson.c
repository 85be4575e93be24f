/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdmetajson
 * @title: JSON records
 * @short_description: reading and writing the ppd metas as JSON
 *
 * A record is one JSON object: `{"version": 1, "pts": …, "ego_motion": {…},
 * "objects": […], "tracks": […], "events": […]}`, each meta key present only
 * when the buffer has that meta. docs/metadata.md describes every field.
 * Non-finite numbers and unknown times are written as `null`; unknown keys
 * are ignored on reading, so that older readers accept newer minor additions.
 */
#include "ppd/ppdmetajson.h"
#include "ppd/ppdmeta-enumtypes.h"

#include <json-glib/json-glib.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

typedef enum {
  FIELD_BOOL,
  FIELD_INT,
  FIELD_UINT,
  FIELD_UINT64,
  FIELD_CLOCK_TIME,
  FIELD_DOUBLE,
  FIELD_FLOAT,
  FIELD_QUARK,
  FIELD_ENUM,
  FIELD_HOMOGRAPHY,             /* gdouble[9] */
  FIELD_ACTORS,                 /* PpdEvent.actors with PpdEvent.n_actors */
} FieldKind;

typedef struct {
  const gchar *name;
  FieldKind kind;
  gsize offset;
  GType (*enum_type) (void);
} Field;

#define F(name, kind, type, member) { name, kind, offsetof (type, member), NULL }
#define E(name, type, member, get_type) { name, FIELD_ENUM, offsetof (type, member), get_type }

static const Field ego_fields[] = {
  F ("valid", FIELD_BOOL, PpdEgoMotionMeta, valid),
  F ("x", FIELD_DOUBLE, PpdEgoMotionMeta, x),
  F ("y", FIELD_DOUBLE, PpdEgoMotionMeta, y),
  F ("z", FIELD_DOUBLE, PpdEgoMotionMeta, z),
  F ("yaw", FIELD_DOUBLE, PpdEgoMotionMeta, yaw),
  F ("pitch", FIELD_DOUBLE, PpdEgoMotionMeta, pitch),
  F ("roll", FIELD_DOUBLE, PpdEgoMotionMeta, roll),
  F ("speed", FIELD_DOUBLE, PpdEgoMotionMeta, speed),
  F ("accel_long", FIELD_DOUBLE, PpdEgoMotionMeta, accel_long),
  F ("accel_lat", FIELD_DOUBLE, PpdEgoMotionMeta, accel_lat),
  F ("yaw_rate", FIELD_DOUBLE, PpdEgoMotionMeta, yaw_rate),
  F ("inliers", FIELD_UINT, PpdEgoMotionMeta, inliers),
  F ("quality", FIELD_DOUBLE, PpdEgoMotionMeta, quality),
  F ("homography", FIELD_HOMOGRAPHY, PpdEgoMotionMeta, homography),
  F ("homography_width", FIELD_UINT, PpdEgoMotionMeta, homography_width),
  F ("homography_height", FIELD_UINT, PpdEgoMotionMeta, homography_height),
};

static const Field object_fields[] = {
  F ("id", FIELD_UINT, PpdObject, id),
  E ("class", PpdObject, object_class, ppd_object_class_get_type),
  E ("vehicle_type", PpdObject, vehicle_type, ppd_vehicle_type_get_type),
  F ("x", FIELD_INT, PpdObject, x),
  F ("y", FIELD_INT, PpdObject, y),
  F ("w", FIELD_INT, PpdObject, w),
  F ("h", FIELD_INT, PpdObject, h),
  F ("score", FIELD_FLOAT, PpdObject, score),
  F ("detector", FIELD_QUARK, PpdObject, detector),
  F ("has_ground", FIELD_BOOL, PpdObject, has_ground),
  F ("ground_x", FIELD_DOUBLE, PpdObject, ground_x),
  F ("ground_z", FIELD_DOUBLE, PpdObject, ground_z),
};

static const Field track_fields[] = {
  F ("id", FIELD_UINT64, PpdTrack, id),
  E ("class", PpdTrack, object_class, ppd_object_class_get_type),
  E ("vehicle_type", PpdTrack, vehicle_type, ppd_vehicle_type_get_type),
  F ("x", FIELD_INT, PpdTrack, x),
  F ("y", FIELD_INT, PpdTrack, y),
  F ("w", FIELD_INT, PpdTrack, w),
  F ("h", FIELD_INT, PpdTrack, h),
  F ("score", FIELD_FLOAT, PpdTrack, score),
  E ("state", PpdTrack, state, ppd_track_state_get_type),
  F ("age", FIELD_UINT, PpdTrack, age),
  F ("missed", FIELD_UINT, PpdTrack, missed),
  F ("first_seen", FIELD_CLOCK_TIME, PpdTrack, first_seen),
  F ("last_seen", FIELD_CLOCK_TIME, PpdTrack, last_seen),
  F ("ego_x", FIELD_DOUBLE, PpdTrack, ego_x),
  F ("ego_z", FIELD_DOUBLE, PpdTrack, ego_z),
  F ("ego_vx", FIELD_DOUBLE, PpdTrack, ego_vx),
  F ("ego_vz", FIELD_DOUBLE, PpdTrack, ego_vz),
  F ("world_x", FIELD_DOUBLE, PpdTrack, world_x),
  F ("world_z", FIELD_DOUBLE, PpdTrack, world_z),
  F ("world_vx", FIELD_DOUBLE, PpdTrack, world_vx),
  F ("world_vz", FIELD_DOUBLE, PpdTrack, world_vz),
};

static const Field event_fields[] = {
  F ("id", FIELD_UINT64, PpdEvent, id),
  F ("type", FIELD_QUARK, PpdEvent, event_type),
  F ("complete", FIELD_BOOL, PpdEvent, complete),
  F ("start_running_time", FIELD_CLOCK_TIME, PpdEvent, start_running_time),
  F ("end_running_time", FIELD_CLOCK_TIME, PpdEvent, end_running_time),
  F ("start_stream_time", FIELD_CLOCK_TIME, PpdEvent, start_stream_time),
  F ("end_stream_time", FIELD_CLOCK_TIME, PpdEvent, end_stream_time),
  F ("confidence", FIELD_DOUBLE, PpdEvent, confidence),
  F ("actors", FIELD_ACTORS, PpdEvent, actors),
  E ("cause", PpdEvent, cause, ppd_object_class_get_type),
  F ("mean_speed", FIELD_DOUBLE, PpdEvent, mean_speed),
  F ("distance", FIELD_DOUBLE, PpdEvent, distance),
  F ("start_x", FIELD_DOUBLE, PpdEvent, start_x),
  F ("start_z", FIELD_DOUBLE, PpdEvent, start_z),
  F ("end_x", FIELD_DOUBLE, PpdEvent, end_x),
  F ("end_z", FIELD_DOUBLE, PpdEvent, end_z),
  F ("stop_distance", FIELD_DOUBLE, PpdEvent, stop_distance),
  F ("peak_deceleration", FIELD_DOUBLE, PpdEvent, peak_deceleration),
};

#undef F
#undef E

/* ---- writing ----------------------------------------------------------
 * Written straight into a GString rather than through JsonBuilder: a record
 * per frame is on the hot path of ppdmetadump, and doubles are written in
 * their shortest form that reads back to the same bits (JsonGenerator writes
 * 17 digits, "0.41999999999999998" for 0.42). */

/* The shortest of %.{min_digits..max_digits}g that reads back as @v, in
 * double precision or, with @as_float, in single precision. */
static void
put_number (GString * out, gdouble v, gint min_digits, gint max_digits,
    gboolean as_float)
{
  static const gchar *formats[] = { "%.1g", "%.2g", "%.3g", "%.4g", "%.5g",
    "%.6g", "%.7g", "%.8g", "%.9g", "%.10g", "%.11g", "%.12g", "%.13g",
    "%.14g", "%.15g", "%.16g", "%.17g"
  };
  gchar buf[G_ASCII_DTOSTR_BUF_SIZE];
  gint digits;

  /* JSON has no NaN or infinity. */
  if (!isfinite (v)) {
    g_string_append (out, "null");
    return;
  }
  for (digits = min_digits; digits <= max_digits; digits++) {
    gdouble back;
    g_ascii_formatd (buf, sizeof (buf), formats[digits - 1], v);
    back = g_ascii_strtod (buf, NULL);
    if (as_float ? (gfloat) back == (gfloat) v : back == v)
      break;
  }
  g_string_append (out, buf);
  /* Keep a decimal point or exponent so the reader sees a number type of
   * double; integers stay readable ("2.0"). */
  if (!strpbrk (buf, ".eEn"))
    g_string_append (out, ".0");
}

static void
put_double (GString * out, gdouble v)
{
  put_number (out, v, 15, 17, FALSE);
}

static void
put_float (GString * out, gfloat v)
{
  put_number (out, v, 6, 9, TRUE);
}

static void
put_string (GString * out, const gchar * s)
{
  gchar *valid = g_utf8_make_valid (s ? s : "", -1);
  const guchar *p;

  g_string_append_c (out, '"');
  for (p = (const guchar *) valid; *p; p++) {
    switch (*p) {
      case '"':
        g_string_append (out, "\\\"");
        break;
      case '\\':
        g_string_append (out, "\\\\");
        break;
      case '\n':
        g_string_append (out, "\\n");
        break;
      case '\r':
        g_string_append (out, "\\r");
        break;
      case '\t':
        g_string_append (out, "\\t");
        break;
      default:
        if (*p < 0x20)
          g_string_append_printf (out, "\\u%04x", *p);
        else
          g_string_append_c (out, (gchar) * p);
    }
  }
  g_string_append_c (out, '"');
  g_free (valid);
}

static void
put_key (GString * out, const gchar * key, gboolean first)
{
  if (!first)
    g_string_append_c (out, ',');
  g_string_append_c (out, '"');
  g_string_append (out, key);
  g_string_append (out, "\":");
}

static void
put_clock_time (GString * out, GstClockTime t)
{
  if (GST_CLOCK_TIME_IS_VALID (t))
    g_string_append_printf (out, "%" G_GUINT64_FORMAT, t);
  else
    g_string_append (out, "null");
}

static void
put_fields (GString * out, const Field * fields, gsize n_fields,
    gconstpointer record)
{
  gsize i;
  guint k;

  g_string_append_c (out, '{');
  for (i = 0; i < n_fields; i++) {
    const Field *f = &fields[i];
    gconstpointer p = (const guint8 *) record + f->offset;

    put_key (out, f->name, i == 0);
    switch (f->kind) {
      case FIELD_BOOL:
        g_string_append (out, *(const gboolean *) p ? "true" : "false");
        break;
      case FIELD_INT:
        g_string_append_printf (out, "%d", *(const gint *) p);
        break;
      case FIELD_UINT:
        g_string_append_printf (out, "%u", *(const guint *) p);
        break;
      case FIELD_UINT64:
        /* The reader takes signed 64-bit integers; the cast round-trips. */
        g_string_append_printf (out, "%" G_GINT64_FORMAT,
            (gint64) * (const guint64 *) p);
        break;
      case FIELD_CLOCK_TIME:
        put_clock_time (out, *(const GstClockTime *) p);
        break;
      case FIELD_DOUBLE:
        put_double (out, *(const gdouble *) p);
        break;
      case FIELD_FLOAT:
        put_float (out, *(const gfloat *) p);
        break;
      case FIELD_QUARK:
        put_string (out, g_quark_to_string (*(const GQuark *) p));
        break;
      case FIELD_ENUM:{
        GEnumClass *klass = g_type_class_ref (f->enum_type ());
        GEnumValue *v = g_enum_get_value (klass, *(const gint *) p);
        /* An out-of-range value is written as a name no reader accepts,
         * rather than silently as another value. */
        put_string (out, v ? v->value_nick : "invalid");
        g_type_class_unref (klass);
        break;
      }
      case FIELD_HOMOGRAPHY:
        g_string_append_c (out, '[');
        for (k = 0; k < 9; k++) {
          if (k)
            g_string_append_c (out, ',');
          put_double (out, ((const gdouble *) p)[k]);
        }
        g_string_append_c (out, ']');
        break;
      case FIELD_ACTORS:{
        const PpdEvent *e = record;
        g_string_append_c (out, '[');
        for (k = 0; k < e->n_actors && k < PPD_EVENT_MAX_ACTORS; k++)
          g_string_append_printf (out, "%s%" G_GINT64_FORMAT, k ? "," : "",
              (gint64) e->actors[k]);
        g_string_append_c (out, ']');
        break;
      }
    }
  }
  g_string_append_c (out, '}');
}

static void
put_records (GString * out, const gchar * key, const Field * fields,
    gsize n_fields, gconstpointer records, guint n, gsize record_size)
{
  guint i;

  put_key (out, key, FALSE);
  g_string_append_c (out, '[');
  for (i = 0; i < n; i++) {
    if (i)
      g_string_append_c (out, ',');
    put_fields (out, fields, n_fields,
        (const guint8 *) records + (gsize) i * record_size);
  }
  g_string_append_c (out, ']');
}

static void
put_ego (GString * out, const PpdEgoMotionMeta * m)
{
  put_key (out, "ego_motion", FALSE);
  put_fields (out, ego_fields, G_N_ELEMENTS (ego_fields), m);
}

static void
put_objects (GString * out, const PpdObjectsMeta * m)
{
  put_records (out, "objects", object_fields, G_N_ELEMENTS (object_fields),
      m->objects, m->n_objects, sizeof (PpdObject));
}

static void
put_tracks (GString * out, const PpdTracksMeta * m)
{
  put_records (out, "tracks", track_fields, G_N_ELEMENTS (track_fields),
      m->tracks, m->n_tracks, sizeof (PpdTrack));
}

static void
put_events (GString * out, const PpdEventMeta * m)
{
  put_records (out, "events", event_fields, G_N_ELEMENTS (event_fields),
      m->events, m->n_events, sizeof (PpdEvent));
}

static GString *
begin_record (void)
{
  GString *out = g_string_sized_new (512);

  g_string_append_printf (out, "{\"version\":%d", PPD_META_JSON_VERSION);
  return out;
}

static gchar *
end_record (GString * out)
{
  g_string_append_c (out, '}');
  return g_string_free (out, FALSE);
}

/**
 * ppd_buffer_metas_to_json:
 * @buffer: a #GstBuffer
 *
 * Writes the buffer's timestamps and every ppd meta on it as one JSON record
 * on a single line (no newline at the end).
 *
 * Returns: (transfer full): the record
 */
gchar *
ppd_buffer_metas_to_json (GstBuffer * buffer)
{
  GString *out;
  PpdEgoMotionMeta *ego;
  PpdObjectsMeta *objects;
  PpdTracksMeta *tracks;
  PpdEventMeta *events;

  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  out = begin_record ();
  put_key (out, "pts", FALSE);
  put_clock_time (out, GST_BUFFER_PTS (buffer));
  put_key (out, "dts", FALSE);
  put_clock_time (out, GST_BUFFER_DTS (buffer));
  put_key (out, "duration", FALSE);
  put_clock_time (out, GST_BUFFER_DURATION (buffer));
  if ((ego = ppd_buffer_get_ego_motion_meta (buffer)))
    put_ego (out, ego);
  if ((objects = ppd_buffer_get_objects_meta (buffer)))
    put_objects (out, objects);
  if ((tracks = ppd_buffer_get_tracks_meta (buffer)))
    put_tracks (out, tracks);
  if ((events = ppd_buffer_get_event_meta (buffer)))
    put_events (out, events);
  return end_record (out);
}

/**
 * ppd_ego_motion_meta_to_json:
 * @meta: a #PpdEgoMotionMeta
 *
 * Returns: (transfer full): a record holding only this meta
 */
gchar *
ppd_ego_motion_meta_to_json (const PpdEgoMotionMeta * meta)
{
  GString *out;

  g_return_val_if_fail (meta != NULL, NULL);
  out = begin_record ();
  put_ego (out, meta);
  return end_record (out);
}

/**
 * ppd_objects_meta_to_json:
 * @meta: a #PpdObjectsMeta
 *
 * Returns: (transfer full): a record holding only this meta
 */
gchar *
ppd_objects_meta_to_json (const PpdObjectsMeta * meta)
{
  GString *out;

  g_return_val_if_fail (meta != NULL, NULL);
  out = begin_record ();
  put_objects (out, meta);
  return end_record (out);
}

/**
 * ppd_tracks_meta_to_json:
 * @meta: a #PpdTracksMeta
 *
 * Returns: (transfer full): a record holding only this meta
 */
gchar *
ppd_tracks_meta_to_json (const PpdTracksMeta * meta)
{
  GString *out;

  g_return_val_if_fail (meta != NULL, NULL);
  out = begin_record ();
  put_tracks (out, meta);
  return end_record (out);
}

/**
 * ppd_event_meta_to_json:
 * @meta: a #PpdEventMeta
 *
 * Returns: (transfer full): a record holding only this meta
 */
gchar *
ppd_event_meta_to_json (const PpdEventMeta * meta)
{
  GString *out;

  g_return_val_if_fail (meta != NULL, NULL);
  out = begin_record ();
  put_events (out, meta);
  return end_record (out);
}

/**
 * ppd_event_to_json:
 * @event: a #PpdEvent
 *
 * One event as an object of a record's "events" list (docs/metadata.md), for
 * a consumer that sends events one by one (a message broker).
 *
 * Returns: (transfer full): the JSON object, on one line
 */
gchar *
ppd_event_to_json (const PpdEvent * event)
{
  GString *out;

  g_return_val_if_fail (event != NULL, NULL);
  out = g_string_sized_new (384);
  put_fields (out, event_fields, G_N_ELEMENTS (event_fields), event);
  return g_string_free (out, FALSE);
}

/* ---- reading ---------------------------------------------------------- */

static gboolean
invalid (GError ** error, const gchar * where, const gchar * field,
    const gchar * what)
{
  g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_INVALID,
      "%s: field \"%s\" %s", where, field, what);
  return FALSE;
}

static gboolean
node_is_number (JsonNode * n)
{
  GType t;

  if (!JSON_NODE_HOLDS_VALUE (n))
    return FALSE;
  t = json_node_get_value_type (n);
  return t == G_TYPE_INT64 || t == G_TYPE_DOUBLE;
}

static gboolean
node_is_int (JsonNode * n)
{
  return JSON_NODE_HOLDS_VALUE (n) && json_node_get_value_type (n) == G_TYPE_INT64;
}

/* A double, or null for NaN. */
static gboolean
read_double (JsonNode * n, gdouble * out)
{
  if (JSON_NODE_HOLDS_NULL (n)) {
    *out = NAN;
    return TRUE;
  }
  if (!node_is_number (n))
    return FALSE;
  *out = json_node_get_double (n);
  return TRUE;
}

static gboolean
read_int_in (JsonNode * n, gint64 lo, gint64 hi, gint64 * out)
{
  if (!node_is_int (n))
    return FALSE;
  *out = json_node_get_int (n);
  return *out >= lo && *out <= hi;
}

static gboolean
read_field (const Field * f, JsonNode * n, gpointer record,
    const gchar * where, GError ** error)
{
  gpointer p = (guint8 *) record + f->offset;
  gint64 i;
  gdouble d;
  guint k;

  switch (f->kind) {
    case FIELD_BOOL:
      if (!JSON_NODE_HOLDS_VALUE (n) ||
          json_node_get_value_type (n) != G_TYPE_BOOLEAN)
        return invalid (error, where, f->name, "is not true or false");
      *(gboolean *) p = json_node_get_boolean (n);
      return TRUE;
    case FIELD_INT:
      if (!read_int_in (n, G_MININT, G_MAXINT, &i))
        return invalid (error, where, f->name, "is not a 32-bit integer");
      *(gint *) p = (gint) i;
      return TRUE;
    case FIELD_UINT:
      if (!read_int_in (n, 0, G_MAXUINT, &i))
        return invalid (error, where, f->name,
            "is not an unsigned 32-bit integer");
      *(guint *) p = (guint) i;
      return TRUE;
    case FIELD_UINT64:
      if (!read_int_in (n, G_MININT64, G_MAXINT64, &i))
        return invalid (error, where, f->name, "is not an integer");
      *(guint64 *) p = (guint64) i;
      return TRUE;
    case FIELD_CLOCK_TIME:
      if (JSON_NODE_HOLDS_NULL (n)) {
        *(GstClockTime *) p = GST_CLOCK_TIME_NONE;
        return TRUE;
      }
      if (!read_int_in (n, 0, G_MAXINT64, &i))
        return invalid (error, where, f->name,
            "is not a time in nanoseconds or null");
      *(GstClockTime *) p = (GstClockTime) i;
      return TRUE;
    case FIELD_DOUBLE:
      if (!read_double (n, (gdouble *) p))
        return invalid (error, where, f->name, "is not a number or null");
      return TRUE;
    case FIELD_FLOAT:
      /* Anything that rounds to a finite float: up to FLT_MAX plus half an
       * ulp (the shortest text of FLT_MAX, 3.4028235e38, reads back above it). */
      if (!read_double (n, &d) || (isfinite (d) && fabs (d) >= 3.4028235677973366e38))
        return invalid (error, where, f->name,
            "is not a single-precision number or null");
      *(gfloat *) p = (gfloat) d;
      return TRUE;
    case FIELD_QUARK:{
      const gchar *s;
      if (!JSON_NODE_HOLDS_VALUE (n) ||
          json_node_get_value_type (n) != G_TYPE_STRING)
        return invalid (error, where, f->name, "is not a string");
      s = json_node_get_string (n);
      *(GQuark *) p = (s && *s) ? g_quark_from_string (s) : 0;
      return TRUE;
    }
    case FIELD_ENUM:{
      GEnumClass *klass;
      GEnumValue *v = NULL;
      if (!JSON_NODE_HOLDS_VALUE (n) ||
          json_node_get_value_type (n) != G_TYPE_STRING)
        return invalid (error, where, f->name, "is not a string");
      klass = g_type_class_ref (f->enum_type ());
      v = g_enum_get_value_by_nick (klass, json_node_get_string (n));
      if (v)
        *(gint *) p = v->value;
      g_type_class_unref (klass);
      if (!v)
        return invalid (error, where, f->name, "has an unknown value");
      return TRUE;
    }
    case FIELD_HOMOGRAPHY:{
      JsonArray *a;
      if (!JSON_NODE_HOLDS_ARRAY (n) ||
          json_array_get_length (a = json_node_get_array (n)) != 9)
        return invalid (error, where, f->name, "is not an array of 9 numbers");
      for (k = 0; k < 9; k++)
        if (!read_double (json_array_get_element (a, k), (gdouble *) p + k))
          return invalid (error, where, f->name,
              "is not an array of 9 numbers");
      return TRUE;
    }
    case FIELD_ACTORS:{
      PpdEvent *e = record;
      JsonArray *a;
      guint len;
      if (!JSON_NODE_HOLDS_ARRAY (n))
        return invalid (error, where, f->name, "is not an array of track ids");
      a = json_node_get_array (n);
      len = json_array_get_length (a);
      if (len > PPD_EVENT_MAX_ACTORS)
        return invalid (error, where, f->name, "names too many actors");
      for (k = 0; k < len; k++) {
        if (!read_int_in (json_array_get_element (a, k), G_MININT64,
                G_MAXINT64, &i))
          return invalid (error, where, f->name,
              "is not an array of track ids");
        e->actors[k] = (guint64) i;
      }
      e->n_actors = len;
      return TRUE;
    }
  }
  g_assert_not_reached ();
  return FALSE;
}

static gboolean
read_fields (JsonNode * node, const Field * fields, gsize n_fields,
    gpointer record, const gchar * where, GError ** error)
{
  JsonObject *o;
  gsize i;

  if (!JSON_NODE_HOLDS_OBJECT (node)) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_INVALID,
        "%s is not a JSON object", where);
    return FALSE;
  }
  o = json_node_get_object (node);
  for (i = 0; i < n_fields; i++) {
    JsonNode *n = json_object_get_member (o, fields[i].name);
    if (n && !read_field (&fields[i], n, record, where, error))
      return FALSE;
  }
  return TRUE;
}

typedef void (*RecordInit) (gpointer record);
typedef gpointer (*RecordAdd) (gpointer meta, gconstpointer record);

/* Reads the array at @key, if present, into a new meta made by @add_meta. */
static gboolean
read_records (JsonObject * root, const gchar * key, const Field * fields,
    gsize n_fields, gsize record_size, RecordInit init,
    gpointer (*add_meta) (GstBuffer *), RecordAdd add, GstBuffer * buffer,
    GError ** error)
{
  JsonNode *n = json_object_get_member (root, key);
  JsonArray *a;
  gpointer meta, record;
  guint i, len;
  gboolean ok = TRUE;

  if (!n)
    return TRUE;
  if (!JSON_NODE_HOLDS_ARRAY (n)) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_INVALID,
        "\"%s\" is not an array", key);
    return FALSE;
  }
  a = json_node_get_array (n);
  len = json_array_get_length (a);
  meta = add_meta (buffer);
  record = g_malloc (record_size);
  for (i = 0; ok && i < len; i++) {
    gchar *where = g_strdup_printf ("%s[%u]", key, i);
    if (init)
      init (record);
    else
      memset (record, 0, record_size);
    ok = read_fields (json_array_get_element (a, i), fields, n_fields, record,
        where, error);
    if (ok)
      add (meta, record);
    g_free (where);
  }
  g_free (record);
  return ok;
}

static gboolean
read_record (JsonObject * root, GstBuffer * buffer, GError ** error)
{
  JsonNode *n;

  if ((n = json_object_get_member (root, "ego_motion"))) {
    PpdEgoMotionMeta *ego = ppd_buffer_add_ego_motion_meta (buffer);
    if (!read_fields (n, ego_fields, G_N_ELEMENTS (ego_fields), ego,
            "ego_motion", error))
      return FALSE;
  }
  return read_records (root, "objects", object_fields,
      G_N_ELEMENTS (object_fields), sizeof (PpdObject), NULL,
      (gpointer (*)(GstBuffer *)) ppd_buffer_add_objects_meta,
      (RecordAdd) ppd_objects_meta_add_object, buffer, error)
      && read_records (root, "tracks", track_fields,
      G_N_ELEMENTS (track_fields), sizeof (PpdTrack),
      (RecordInit) ppd_track_init,
      (gpointer (*)(GstBuffer *)) ppd_buffer_add_tracks_meta,
      (RecordAdd) ppd_tracks_meta_add_track, buffer, error)
      && read_records (root, "events", event_fields,
      G_N_ELEMENTS (event_fields), sizeof (PpdEvent),
      (RecordInit) ppd_event_init,
      (gpointer (*)(GstBuffer *)) ppd_buffer_add_event_meta,
      (RecordAdd) ppd_event_meta_add_event, buffer, error);
}

/**
 * ppd_buffer_add_metas_from_json:
 * @buffer: a writable #GstBuffer
 * @json: a JSON record, as ppd_buffer_metas_to_json() or ppdmetadump write it
 * @error: return location for a #GError, or %NULL
 *
 * Adds the metas a record describes to @buffer: all of them, or none when the
 * record is not valid. The record's timestamps are not applied.
 *
 * Returns: %TRUE on success, %FALSE with @error set otherwise
 */
gboolean
ppd_buffer_add_metas_from_json (GstBuffer * buffer, const gchar * json,
    GError ** error)
{
  JsonParser *parser;
  JsonNode *root, *version;
  GError *err = NULL;
  GstBuffer *staging;
  gboolean ok = FALSE;

  g_return_val_if_fail (GST_IS_BUFFER (buffer), FALSE);
  g_return_val_if_fail (json != NULL, FALSE);
  g_return_val_if_fail (error == NULL || *error == NULL, FALSE);

  parser = json_parser_new_immutable ();
  if (!json_parser_load_from_data (parser, json, -1, &err)) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_SYNTAX,
        "not a JSON text: %s", err->message);
    g_clear_error (&err);
    goto out;
  }
  root = json_parser_get_root (parser);
  if (!root) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_SYNTAX,
        "not a JSON text: it is empty");
    goto out;
  }
  if (!JSON_NODE_HOLDS_OBJECT (root)) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_INVALID,
        "a ppd meta record is a JSON object");
    goto out;
  }
  version = json_object_get_member (json_node_get_object (root), "version");
  if (!version || !node_is_int (version)) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_VERSION,
        "the record has no integer \"version\"");
    goto out;
  }
  if (json_node_get_int (version) < 1 ||
      json_node_get_int (version) > PPD_META_JSON_VERSION) {
    g_set_error (error, PPD_META_ERROR, PPD_META_ERROR_VERSION,
        "record version %" G_GINT64_FORMAT " is not one this library reads "
        "(1 to %d)", json_node_get_int (version), PPD_META_JSON_VERSION);
    goto out;
  }

  /* Read into a scratch buffer, then copy over: all metas or none. */
  staging = gst_buffer_new ();
  ok = read_record (json_node_get_object (root), staging, error);
  if (ok)
    ok = gst_buffer_copy_into (buffer, staging, GST_BUFFER_COPY_META, 0, -1);
  gst_buffer_unref (staging);
out:
  g_object_unref (parser);
  return ok;
}
