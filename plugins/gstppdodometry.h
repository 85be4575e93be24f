/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_ODOMETRY (gst_ppd_odometry_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdOdometry, gst_ppd_odometry, GST, PPD_ODOMETRY, GstVideoFilter)

GST_ELEMENT_REGISTER_DECLARE (ppdodometry);

G_END_DECLS
