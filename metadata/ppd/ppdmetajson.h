/* JSON records of the ppd metas.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>
#include <ppd/ppdegomotionmeta.h>
#include <ppd/ppdobjectsmeta.h>
#include <ppd/ppdtracksmeta.h>
#include <ppd/ppdeventmeta.h>

G_BEGIN_DECLS

/**
 * PPD_META_JSON_VERSION:
 *
 * Version of the JSON records this library writes, and the newest it reads.
 */
#define PPD_META_JSON_VERSION 1

gchar *ppd_buffer_metas_to_json (GstBuffer *buffer);
gboolean ppd_buffer_add_metas_from_json (GstBuffer *buffer, const gchar *json,
    GError **error);

gchar *ppd_ego_motion_meta_to_json (const PpdEgoMotionMeta *meta);
gchar *ppd_objects_meta_to_json (const PpdObjectsMeta *meta);
gchar *ppd_tracks_meta_to_json (const PpdTracksMeta *meta);
gchar *ppd_event_meta_to_json (const PpdEventMeta *meta);
gchar *ppd_event_to_json (const PpdEvent *event);

G_END_DECLS
