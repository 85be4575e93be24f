/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* What every ppd element's class says of itself besides its properties
 * (ppdproperties.h): its pads and metadata, and the enum types of its
 * properties. */
#pragma once

#include <gst/gst.h>

/* The pads of an element that gives what it takes: `sink_template` and
 * `src_template`, both always there, both of the caps string `caps`. */
#define PPD_FILTER_PAD_TEMPLATES(caps) \
  static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink", \
      GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (caps)); \
  static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src", \
      GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (caps))

/* Adds the pad templates, `sink` then `src` (either may be NULL), and the
 * metadata gst-inspect-1.0 shows, by the one author of every ppd element. */
static inline void
ppd_element_class_describe (GstElementClass * klass, const char *longname,
    const char *classification, const char *description, GstStaticPadTemplate * sink,
    GstStaticPadTemplate * src)
{
  if (sink)
    gst_element_class_add_static_pad_template (klass, sink);
  if (src)
    gst_element_class_add_static_pad_template (klass, src);
  gst_element_class_set_static_metadata (klass, longname, classification, description,
      "ppd developers");
}

/* The body of an enum's get_type function: `values` registered as `name`
 * the first time, from any thread. */
static inline GType
ppd_enum_type_once (GType * type, const char *name, const GEnumValue * values)
{
  if (g_once_init_enter (type))
    g_once_init_leave (type, g_enum_register_static (name, values));
  return *type;
}
