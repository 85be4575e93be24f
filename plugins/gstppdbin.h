/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_BIN (gst_ppd_bin_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdBin, gst_ppd_bin, GST, PPD_BIN, GstBin)

GST_ELEMENT_REGISTER_DECLARE (ppdbin);

G_END_DECLS
