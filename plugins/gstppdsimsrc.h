/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/base/gstpushsrc.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_SIM_SRC (gst_ppd_sim_src_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdSimSrc, gst_ppd_sim_src, GST, PPD_SIM_SRC, GstPushSrc)

GST_ELEMENT_REGISTER_DECLARE (ppdsimsrc);

G_END_DECLS
