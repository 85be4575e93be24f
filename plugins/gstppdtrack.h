/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_TRACK (gst_ppd_track_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdTrack, gst_ppd_track, GST, PPD_TRACK, GstVideoFilter)

GST_ELEMENT_REGISTER_DECLARE (ppdtrack);

G_END_DECLS
