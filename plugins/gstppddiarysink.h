/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/base/gstbasesink.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_DIARY_SINK (gst_ppd_diary_sink_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdDiarySink, gst_ppd_diary_sink, GST, PPD_DIARY_SINK, GstBaseSink)

GST_ELEMENT_REGISTER_DECLARE (ppddiarysink);

G_END_DECLS
