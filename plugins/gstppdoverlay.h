/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_OVERLAY (gst_ppd_overlay_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdOverlay, gst_ppd_overlay, GST, PPD_OVERLAY, GstVideoFilter)

GST_ELEMENT_REGISTER_DECLARE (ppdoverlay);

G_END_DECLS
