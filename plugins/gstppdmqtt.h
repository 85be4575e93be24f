/* SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <gst/base/gstbasetransform.h>

G_BEGIN_DECLS

#define GST_TYPE_PPD_MQTT (gst_ppd_mqtt_get_type ())
G_DECLARE_FINAL_TYPE (GstPpdMqtt, gst_ppd_mqtt, GST, PPD_MQTT, GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE (ppdmqtt);

G_END_DECLS
