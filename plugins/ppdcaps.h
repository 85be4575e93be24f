/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* Saying why a sink pad refused caps. A refused caps event only gives the
 * upstream element's "Internal data stream error" (reason not-negotiated);
 * the element that refused posts a warning first naming what it cannot take
 * and what it takes instead (once per caps). */
#pragma once

#include <gst/base/gstbasetransform.h>

/* Call after the parent class answered an ACCEPT_CAPS query on the sink pad. */
void ppd_caps_explain_refusal (GstElement * element, GstPad * pad, GstQuery * query);

/* A GstBaseTransform's query: the answer of `parent` (the element's parent
 * class), and for a refused ACCEPT_CAPS on the sink pad the warning above.
 * For an element whose query does more. */
gboolean ppd_caps_transform_query (GstBaseTransform * trans, GstBaseTransformClass * parent,
    GstPadDirection direction, GstQuery * query);

/* Makes ppd_caps_transform_query() the class's query, chaining to the class's
 * parent: in class_init, for an element with nothing more to answer. */
void ppd_caps_install_transform_query (GstBaseTransformClass * klass);
