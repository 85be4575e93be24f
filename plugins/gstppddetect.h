/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_DETECT (gst_ppd_detect_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdDetect, gst_ppd_detect, GST, PPD_DETECT, GstVideoFilter)

GST_ELEMENT_REGISTER_DECLARE (ppddetect);

G_END_DECLS
