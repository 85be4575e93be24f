/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_EVENT_CLIPS (gst_ppd_event_clips_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdEventClips, gst_ppd_event_clips, GST, PPD_EVENT_CLIPS, GstBin)

GST_ELEMENT_REGISTER_DECLARE (ppdeventclips);

G_END_DECLS
