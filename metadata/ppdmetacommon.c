/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdmetaprivate.h"
#include "ppd/ppdmetatypes.h"
#include "ppd/ppdmeta-enumtypes.h"

#include <math.h>
#include <string.h>

G_DEFINE_QUARK (ppd-meta-error-quark, ppd_meta_error)

gboolean
ppd_record_array_meta_init (GstMeta * meta, gpointer params, GstBuffer * buffer)
{
  PpdRecordArrayMeta *m = (PpdRecordArrayMeta *) meta;
  m->n_items = 0;
  m->items = NULL;
  m->capacity = 0;
  return TRUE;
}

void
ppd_record_array_meta_free (GstMeta * meta, GstBuffer * buffer)
{
  PpdRecordArrayMeta *m = (PpdRecordArrayMeta *) meta;
  g_free (m->items);
  m->items = NULL;
  m->n_items = m->capacity = 0;
}

gpointer
ppd_record_array_meta_append (GstMeta * meta, const PpdRecordLayout * layout,
    gconstpointer record)
{
  PpdRecordArrayMeta *m = (PpdRecordArrayMeta *) meta;
  guint8 *slot;

  if (m->n_items == m->capacity) {
    /* Geometric growth: a frame's records cost O(log n) allocations. */
    guint cap = m->capacity ? m->capacity * 2 : 8;
    m->items = g_realloc_n (m->items, cap, layout->record_size);
    m->capacity = cap;
  }
  slot = (guint8 *) m->items + (gsize) m->n_items * layout->record_size;
  if (record)
    memcpy (slot, record, layout->record_size);
  else
    memset (slot, 0, layout->record_size);
  m->n_items++;
  return slot;
}

static gint
scale_coord (gint v, gint in_size, gint out_size)
{
  return (gint) lround ((gdouble) v * out_size / in_size);
}

gboolean
ppd_record_array_meta_transform (GstBuffer * dest, GstMeta * meta,
    GstBuffer * src, GQuark type, gpointer data, const GstMetaInfo * info,
    const PpdRecordLayout * layout)
{
  PpdRecordArrayMeta *smeta = (PpdRecordArrayMeta *) meta;
  PpdRecordArrayMeta *dmeta;
  gboolean scale;
  guint i;

  scale = GST_VIDEO_META_TRANSFORM_IS_SCALE (type) && layout->box_offset >= 0;
  if (!GST_META_TRANSFORM_IS_COPY (type) && !scale)
    return FALSE;

  dmeta = (PpdRecordArrayMeta *) gst_buffer_add_meta (dest, info, NULL);
  if (!dmeta)
    return FALSE;
  for (i = 0; i < smeta->n_items; i++)
    ppd_record_array_meta_append ((GstMeta *) dmeta, layout,
        (const guint8 *) smeta->items + (gsize) i * layout->record_size);

  if (scale) {
    const GstVideoMetaTransform *t = data;
    gint iw = GST_VIDEO_INFO_WIDTH (t->in_info);
    gint ih = GST_VIDEO_INFO_HEIGHT (t->in_info);
    gint ow = GST_VIDEO_INFO_WIDTH (t->out_info);
    gint oh = GST_VIDEO_INFO_HEIGHT (t->out_info);

    if (iw <= 0 || ih <= 0)
      return TRUE;
    for (i = 0; i < dmeta->n_items; i++) {
      gint *box = (gint *) ((guint8 *) dmeta->items +
          (gsize) i * layout->record_size + layout->box_offset);
      /* Scale the corners, not the size, so that adjacent boxes stay adjacent. */
      gint x1 = scale_coord (box[0], iw, ow), y1 = scale_coord (box[1], ih, oh);
      gint x2 = scale_coord (box[0] + box[2], iw, ow);
      gint y2 = scale_coord (box[1] + box[3], ih, oh);
      box[0] = x1;
      box[1] = y1;
      box[2] = x2 - x1;
      box[3] = y2 - y1;
    }
  }
  return TRUE;
}

const gchar *
ppd_object_class_roi_name (gint object_class, gint vehicle_type)
{
  switch (object_class) {
    case PPD_OBJECT_CLASS_PEDESTRIAN:
      return "pedestrian";
    case PPD_OBJECT_CLASS_CYCLIST:
      return "cyclist";
    case PPD_OBJECT_CLASS_VEHICLE:
      switch (vehicle_type) {
        case PPD_VEHICLE_TYPE_CAR:
          return "car";
        case PPD_VEHICLE_TYPE_BUS:
          return "bus";
        case PPD_VEHICLE_TYPE_TRUCK:
          return "truck";
        default:
          return "vehicle";
      }
    default:
      return "object";
  }
}

void
ppd_add_roi_meta (GstBuffer * buffer, gint object_class, gint vehicle_type,
    gint id, gint x, gint y, gint w, gint h, gdouble score, gboolean is_track,
    guint64 track_id)
{
  GstVideoRegionOfInterestMeta *roi;

  /* GstVideoRegionOfInterestMeta has unsigned coordinates: clip to the frame's
   * positive quadrant rather than wrap around. */
  if (x < 0) {
    w += x;
    x = 0;
  }
  if (y < 0) {
    h += y;
    y = 0;
  }
  if (w <= 0 || h <= 0)
    return;
  roi = gst_buffer_add_video_region_of_interest_meta (buffer,
      ppd_object_class_roi_name (object_class, vehicle_type), x, y, w, h);
  roi->id = id;
  roi->parent_id = -1;
  gst_video_region_of_interest_meta_add_param (roi,
      gst_structure_new ("detection", "confidence", G_TYPE_DOUBLE, score,
          NULL));
  if (is_track)
    gst_video_region_of_interest_meta_add_param (roi,
        gst_structure_new ("tracking", "id", G_TYPE_UINT64, track_id, NULL));
}

/* The nick of `value` in the enum `type`; "none" for a value it lacks. The
 * nicks are static strings of the type. */
static const gchar *
enum_nick (GType type, gint value)
{
  GEnumClass *klass = (GEnumClass *) g_type_class_ref (type);
  const GEnumValue *v = g_enum_get_value (klass, value);
  const gchar *nick = v ? v->value_nick : "none";
  g_type_class_unref (klass);
  return nick;
}

/**
 * ppd_object_class_get_nick:
 * @object_class: a class
 *
 * Returns: its public name ("pedestrian", ...), "none" for none or an unknown value
 */
const gchar *
ppd_object_class_get_nick (PpdObjectClass object_class)
{
  return enum_nick (ppd_object_class_get_type (), object_class);
}

/**
 * ppd_object_class_from_nick:
 * @nick: a public name, as ppd_object_class_get_nick() gives
 *
 * Returns: its class, %PPD_OBJECT_CLASS_NONE for a name it does not know
 */
PpdObjectClass
ppd_object_class_from_nick (const gchar * nick)
{
  GEnumClass *klass = (GEnumClass *) g_type_class_ref (ppd_object_class_get_type ());
  const GEnumValue *v = nick ? g_enum_get_value_by_nick (klass, nick) : NULL;
  const PpdObjectClass c = v ? (PpdObjectClass) v->value : PPD_OBJECT_CLASS_NONE;
  g_type_class_unref (klass);
  return c;
}

/**
 * ppd_vehicle_type_get_nick:
 * @vehicle_type: a vehicle type
 *
 * Returns: its public name ("car", ...), "none" for none or an unknown value
 */
const gchar *
ppd_vehicle_type_get_nick (PpdVehicleType vehicle_type)
{
  return enum_nick (ppd_vehicle_type_get_type (), vehicle_type);
}
