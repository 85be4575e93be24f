/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:ppdobjectsmeta
 * @title: PpdObjectsMeta
 * @short_description: the detections of a frame
 */
#include "ppd/ppdobjectsmeta.h"
#include "ppdmetaprivate.h"

#include <stddef.h>

static const PpdRecordLayout objects_layout = {
  sizeof (PpdObject), offsetof (PpdObject, x)
};

GType
ppd_objects_meta_api_get_type (void)
{
  static GType type = 0;
  static const gchar *tags[] = { GST_META_TAG_VIDEO_STR,
    GST_META_TAG_VIDEO_SIZE_STR, GST_META_TAG_VIDEO_ORIENTATION_STR, NULL
  };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("PpdObjectsMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return type;
}

static gboolean
objects_meta_transform (GstBuffer * dest, GstMeta * meta, GstBuffer * src,
    GQuark type, gpointer data)
{
  return ppd_record_array_meta_transform (dest, meta, src, type, data,
      PPD_OBJECTS_META_INFO, &objects_layout);
}

/**
 * ppd_objects_meta_get_info:
 *
 * Returns: (transfer none): the #GstMetaInfo of #PpdObjectsMeta
 */
const GstMetaInfo *
ppd_objects_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  G_STATIC_ASSERT (offsetof (PpdObjectsMeta, n_objects) ==
      offsetof (PpdRecordArrayMeta, n_items));
  G_STATIC_ASSERT (offsetof (PpdObjectsMeta, objects) ==
      offsetof (PpdRecordArrayMeta, items));
  G_STATIC_ASSERT (offsetof (PpdObjectsMeta, capacity) ==
      offsetof (PpdRecordArrayMeta, capacity));

  if (g_once_init_enter ((GstMetaInfo **) & info)) {
    const GstMetaInfo *i = gst_meta_register (PPD_OBJECTS_META_API_TYPE,
        "PpdObjectsMeta", sizeof (PpdObjectsMeta), ppd_record_array_meta_init,
        ppd_record_array_meta_free, objects_meta_transform);
    g_once_init_leave ((GstMetaInfo **) & info, (GstMetaInfo *) i);
  }
  return info;
}

/**
 * ppd_buffer_add_objects_meta:
 * @buffer: a writable #GstBuffer
 *
 * Adds an empty objects meta.
 *
 * Returns: (transfer none): the new meta
 */
PpdObjectsMeta *
ppd_buffer_add_objects_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdObjectsMeta *) gst_buffer_add_meta (buffer, PPD_OBJECTS_META_INFO,
      NULL);
}

/**
 * ppd_buffer_get_objects_meta:
 * @buffer: a #GstBuffer
 *
 * Returns: (transfer none) (nullable): the buffer's objects meta, or %NULL
 */
PpdObjectsMeta *
ppd_buffer_get_objects_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (PpdObjectsMeta *) gst_buffer_get_meta (buffer,
      PPD_OBJECTS_META_API_TYPE);
}

/**
 * ppd_objects_meta_add_object:
 * @meta: a #PpdObjectsMeta
 * @object: the detection to copy in
 *
 * Returns: (transfer none): the stored copy, valid until the next addition
 */
PpdObject *
ppd_objects_meta_add_object (PpdObjectsMeta * meta, const PpdObject * object)
{
  g_return_val_if_fail (meta != NULL && object != NULL, NULL);
  return ppd_record_array_meta_append ((GstMeta *) meta, &objects_layout,
      object);
}

/**
 * ppd_objects_meta_get_n_objects:
 * @meta: a #PpdObjectsMeta
 *
 * Returns: the number of detections
 */
guint
ppd_objects_meta_get_n_objects (const PpdObjectsMeta * meta)
{
  g_return_val_if_fail (meta != NULL, 0);
  return meta->n_objects;
}

/**
 * ppd_objects_meta_get_object:
 * @meta: a #PpdObjectsMeta
 * @index: from 0 to n_objects - 1
 *
 * Returns: (transfer none) (nullable): the detection, or %NULL past the end
 */
PpdObject *
ppd_objects_meta_get_object (PpdObjectsMeta * meta, guint index)
{
  g_return_val_if_fail (meta != NULL, NULL);
  return index < meta->n_objects ? &meta->objects[index] : NULL;
}

/**
 * ppd_buffer_add_objects_roi_metas:
 * @buffer: a writable #GstBuffer
 * @meta: the objects meta of @buffer
 *
 * Adds a #GstVideoRegionOfInterestMeta for every detection, so that stock
 * elements and tools see the boxes. The ppd meta stays the reference: its
 * labels and scores survive scaling, a region-of-interest's params need not.
 */
void
ppd_buffer_add_objects_roi_metas (GstBuffer * buffer,
    const PpdObjectsMeta * meta)
{
  guint i;

  g_return_if_fail (GST_IS_BUFFER (buffer) && meta != NULL);
  for (i = 0; i < meta->n_objects; i++) {
    const PpdObject *o = &meta->objects[i];
    ppd_add_roi_meta (buffer, o->object_class, o->vehicle_type, (gint) o->id,
        o->x, o->y, o->w, o->h, o->score, FALSE, 0);
  }
}

/**
 * ppd_object_get_detector_name:
 * @object: a #PpdObject
 *
 * Returns: (nullable): the name of the detector that found it
 */
const gchar *
ppd_object_get_detector_name (const PpdObject * object)
{
  g_return_val_if_fail (object != NULL, NULL);
  return g_quark_to_string (object->detector);
}

/**
 * ppd_object_set_detector_name:
 * @object: a #PpdObject
 * @name: (nullable): the detector's name
 */
void
ppd_object_set_detector_name (PpdObject * object, const gchar * name)
{
  g_return_if_fail (object != NULL);
  object->detector = name ? g_quark_from_string (name) : 0;
}
