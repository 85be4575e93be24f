/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_SRC (gst_ppd_src_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdSrc, gst_ppd_src, GST, PPD_SRC, GstBin)

GST_ELEMENT_REGISTER_DECLARE (ppdsrc);

G_END_DECLS
