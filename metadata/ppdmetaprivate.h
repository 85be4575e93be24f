/* Internal helpers shared by the ppd metas. Not installed.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>

G_BEGIN_DECLS

/* PpdObjectsMeta, PpdTracksMeta and PpdEventMeta share this layout: a growable
 * array of fixed-size records after the GstMeta. */
typedef struct {
  GstMeta meta;
  guint n_items;
  gpointer items;
  guint capacity;
} PpdRecordArrayMeta;

/* How one array meta's records look: size, and where their pixel box is
 * (gint x, y, w, h in a row), or -1 when they have none. */
typedef struct {
  gsize record_size;
  gssize box_offset;
} PpdRecordLayout;

gboolean ppd_record_array_meta_init (GstMeta * meta, gpointer params,
    GstBuffer * buffer);
void ppd_record_array_meta_free (GstMeta * meta, GstBuffer * buffer);
gboolean ppd_record_array_meta_transform (GstBuffer * dest, GstMeta * meta,
    GstBuffer * src, GQuark type, gpointer data, const GstMetaInfo * info,
    const PpdRecordLayout * layout);
gpointer ppd_record_array_meta_append (GstMeta * meta,
    const PpdRecordLayout * layout, gconstpointer record);

const gchar *ppd_object_class_roi_name (gint object_class, gint vehicle_type);
void ppd_add_roi_meta (GstBuffer * buffer, gint object_class, gint vehicle_type,
    gint id, gint x, gint y, gint w, gint h, gdouble score, gboolean is_track,
    guint64 track_id);

G_END_DECLS
