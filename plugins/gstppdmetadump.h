/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/base/gstbasetransform.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_META_DUMP (gst_ppd_meta_dump_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdMetaDump, gst_ppd_meta_dump, GST, PPD_META_DUMP,
    GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE (ppdmetadump);

G_END_DECLS
