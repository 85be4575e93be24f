/* PpdObjectsMeta: the detections of one frame.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>
#include <ppd/ppdmetatypes.h>

G_BEGIN_DECLS

#define PPD_OBJECTS_META_API_TYPE (ppd_objects_meta_api_get_type ())
#define PPD_OBJECTS_META_INFO (ppd_objects_meta_get_info ())

/**
 * PpdObject:
 * @id: index of the detection within its frame
 * @object_class: what was detected
 * @vehicle_type: subtype when @object_class is %PPD_OBJECT_CLASS_VEHICLE
 * @x: left edge of the box, pixels
 * @y: top edge of the box, pixels
 * @w: box width, pixels
 * @h: box height, pixels
 * @score: detector confidence, 0 to 1
 * @detector: #GQuark of the detector's name (for example "hog-daimler")
 * @has_ground: whether @ground_x and @ground_z are known
 * @ground_x: lateral position of the box's bottom centre on the road, metres, ego frame
 * @ground_z: forward position of the box's bottom centre on the road, metres, ego frame
 *
 * One detection. Shaped after GStreamer 1.24's object-detection analytics
 * record (label, location, confidence) so that a port is mechanical.
 */
typedef struct {
  guint id;
  PpdObjectClass object_class;
  PpdVehicleType vehicle_type;
  gint x;
  gint y;
  gint w;
  gint h;
  gfloat score;
  GQuark detector;
  gboolean has_ground;
  gdouble ground_x;
  gdouble ground_z;
} PpdObject;

typedef struct _PpdObjectsMeta PpdObjectsMeta;

/**
 * PpdObjectsMeta:
 * @meta: parent #GstMeta
 * @n_objects: number of detections
 * @objects: (array length=n_objects): the detections
 *
 * The detections of a frame, attached by ppddetect on every frame its detector
 * ran on, even when nothing was found; a frame without this meta was not
 * searched. Tagged video, size and orientation: scaling rescales the boxes.
 */
struct _PpdObjectsMeta {
  GstMeta meta;

  guint n_objects;
  PpdObject *objects;

  /*< private >*/
  guint capacity;
};

GType ppd_objects_meta_api_get_type (void);
const GstMetaInfo *ppd_objects_meta_get_info (void);

PpdObjectsMeta *ppd_buffer_add_objects_meta (GstBuffer *buffer);
PpdObjectsMeta *ppd_buffer_get_objects_meta (GstBuffer *buffer);

PpdObject *ppd_objects_meta_add_object (PpdObjectsMeta *meta, const PpdObject *object);
guint ppd_objects_meta_get_n_objects (const PpdObjectsMeta *meta);
PpdObject *ppd_objects_meta_get_object (PpdObjectsMeta *meta, guint index);
void ppd_buffer_add_objects_roi_metas (GstBuffer *buffer, const PpdObjectsMeta *meta);

const gchar *ppd_object_get_detector_name (const PpdObject *object);
void ppd_object_set_detector_name (PpdObject *object, const gchar *name);

G_END_DECLS
