/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdcaps.h"

#include <string>

void
ppd_caps_explain_refusal (GstElement * element, GstPad * pad, GstQuery * query)
{
  GstCaps *caps = NULL;
  gboolean accepted = TRUE;
  gst_query_parse_accept_caps (query, &caps);
  gst_query_parse_accept_caps_result (query, &accepted);
  if (accepted || !caps || !gst_caps_is_fixed (caps))
    return;

  gchar *what = gst_caps_to_string (caps);
  const gchar *last = (const gchar *) g_object_get_data (G_OBJECT (element), "ppd-refused-caps");
  if (last && g_str_equal (last, what)) {
    g_free (what);
    return;
  }

  /* What of the caps falls outside the pad's template, field by field. */
  GstCaps *templ = gst_pad_get_pad_template_caps (pad);
  const GstStructure *got = gst_caps_get_structure (caps, 0);
  std::string why;
  for (guint i = 0; i < gst_caps_get_size (templ) && why.empty (); i++) {
    const GstStructure *t = gst_caps_get_structure (templ, i);
    if (!gst_structure_has_name (t, gst_structure_get_name (got)))
      continue;
    for (gint f = 0; f < gst_structure_n_fields (t); f++) {
      const gchar *field = gst_structure_nth_field_name (t, f);
      const GValue *want = gst_structure_get_value (t, field);
      const GValue *have = gst_structure_get_value (got, field);
      if (!have || gst_value_intersect (NULL, have, want))
        continue;
      gchar *h = gst_value_serialize (have), *w = gst_value_serialize (want);
      std::string allowed = w ? w : "?";
      /* { (string)GRAY8, (string)I420 } reads better as { GRAY8, I420 } */
      for (std::size_t at; (at = allowed.find ("(string)")) != std::string::npos;)
        allowed.erase (at, 8);
      if (!why.empty ())
        why += "; ";
      why += std::string (field) + " " + (h ? h : "?") + " is not in " + allowed;
      g_free (h);
      g_free (w);
    }
  }
  if (why.empty ())
    why = std::string ("not ") + gst_structure_get_name (gst_caps_get_structure (templ, 0));
  gst_caps_unref (templ);

  GST_ELEMENT_WARNING (element, CORE, NEGOTIATION,
      ("%s cannot take this video: %s.", GST_ELEMENT_NAME (element), why.c_str ()),
      ("refused %s", what));
  g_object_set_data_full (G_OBJECT (element), "ppd-refused-caps", what, g_free);
}

gboolean
ppd_caps_transform_query (GstBaseTransform * trans, GstBaseTransformClass * parent,
    GstPadDirection direction, GstQuery * query)
{
  const gboolean ret = parent->query (trans, direction, query);
  if (direction == GST_PAD_SINK && GST_QUERY_TYPE (query) == GST_QUERY_ACCEPT_CAPS)
    ppd_caps_explain_refusal (GST_ELEMENT (trans), GST_BASE_TRANSFORM_SINK_PAD (trans), query);
  return ret;
}

/* The installed query: the parent is the nearest class above the one that
 * installed it. */
static gboolean
installed_query (GstBaseTransform * trans, GstPadDirection direction, GstQuery * query)
{
  gpointer klass = GST_BASE_TRANSFORM_GET_CLASS (trans);
  while (GST_BASE_TRANSFORM_CLASS (klass)->query == installed_query)
    klass = g_type_class_peek_parent (klass);
  return ppd_caps_transform_query (trans, GST_BASE_TRANSFORM_CLASS (klass), direction, query);
}

void
ppd_caps_install_transform_query (GstBaseTransformClass * klass)
{
  klass->query = GST_DEBUG_FUNCPTR (installed_query);
}
