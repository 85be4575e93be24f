/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/base/gstbasetransform.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_EVENTS (gst_ppd_events_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdEvents, gst_ppd_events, GST, PPD_EVENTS, GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE (ppdevents);

G_END_DECLS
