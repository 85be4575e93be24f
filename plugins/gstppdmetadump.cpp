/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdmetadump
 * @title: ppdmetadump
 *
 * Passes buffers through untouched and writes every ppd meta of every buffer
 * (ego motion, objects, tracks, events) with the buffer's timestamps as one
 * JSON record per line, in the format of docs/metadata.md. Each line is
 * flushed as it is written, so a reader can follow the file live and nothing
 * already written is lost if the pipeline dies.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 ppdsimsrc num-buffers=300 ! ppdodometry ! ppdmetadump location=metas.jsonl ! fakesink
 * ]| writes the ego motion of 10 s of a simulated drive to metas.jsonl.
 */
#include "gstppdmetadump.h"
#include "ppdelement.h"
#include "ppdproperties.h"

#include <ppd/ppdmeta.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_meta_dump_debug);
#define GST_CAT_DEFAULT gst_ppd_meta_dump_debug

struct _GstPpdMetaDump {
  GstBaseTransform parent;

  gchar *location;              /* NULL: standard output */
  FILE *file;
  guint64 lines;
};

enum { PROP_0, PROP_LOCATION };

G_DEFINE_TYPE (GstPpdMetaDump, gst_ppd_meta_dump, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE (ppdmetadump, "ppdmetadump", GST_RANK_NONE,
    GST_TYPE_PPD_META_DUMP);

PPD_FILTER_PAD_TEMPLATES ("ANY");

/* location, documented in the class init. */
#define DUMP(member) PPD_MEMBER (GstPpdMetaDump, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_LOCATION, "location", "Location",
      "File to write one JSON record per buffer to (default: standard output)",
      DUMP (location), NULL),
};

static void
gst_ppd_meta_dump_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstPpdMetaDump *self = GST_PPD_META_DUMP (object);

  /* The file is opened at start with the location of then. */
  GST_OBJECT_LOCK (self);
  const gboolean running = self->file != NULL;
  if (!running && !ppd_properties_store (object, prop_id, value, pspec))
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
  GST_OBJECT_UNLOCK (self);
  if (running)
    g_warning ("ppdmetadump: location cannot change while running");
}

static gboolean
gst_ppd_meta_dump_start (GstBaseTransform * trans)
{
  GstPpdMetaDump *self = GST_PPD_META_DUMP (trans);
  gchar *location;

  GST_OBJECT_LOCK (self);
  location = g_strdup (self->location);
  GST_OBJECT_UNLOCK (self);

  FILE *file = stdout;
  if (location && *location) {
    file = fopen (location, "w");
    if (!file) {
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
          ("Could not open \"%s\" for writing.", location),
          ("fopen: %s", g_strerror (errno)));
      g_free (location);
      return FALSE;
    }
  }
  g_free (location);
  GST_OBJECT_LOCK (self);
  self->file = file;
  self->lines = 0;
  GST_OBJECT_UNLOCK (self);
  return TRUE;
}

static gboolean
gst_ppd_meta_dump_stop (GstBaseTransform * trans)
{
  GstPpdMetaDump *self = GST_PPD_META_DUMP (trans);

  GST_OBJECT_LOCK (self);
  FILE *file = self->file;
  self->file = NULL;
  GST_OBJECT_UNLOCK (self);
  if (file && file != stdout)
    fclose (file);
  else if (file)
    fflush (file);
  GST_DEBUG_OBJECT (self, "wrote %" G_GUINT64_FORMAT " records", self->lines);
  return TRUE;
}

static GstFlowReturn
gst_ppd_meta_dump_transform_ip (GstBaseTransform * trans, GstBuffer * buf)
{
  GstPpdMetaDump *self = GST_PPD_META_DUMP (trans);
  gchar *line = ppd_buffer_metas_to_json (buf);
  gboolean ok = fputs (line, self->file) >= 0 && fputc ('\n', self->file) != EOF
      && fflush (self->file) == 0;
  int err = errno;

  g_free (line);
  if (!ok) {
    GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
        ("Could not write the meta record."), ("%s", g_strerror (err)));
    return GST_FLOW_ERROR;
  }
  self->lines++;
  return GST_FLOW_OK;
}

static void
gst_ppd_meta_dump_class_init (GstPpdMetaDumpClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);

  /**
   * GstPpdMetaDump:location:
   *
   * File to write the JSON lines to; standard output when unset or empty.
   * The file is created anew (truncated) when the element starts.
   */
  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->set_property = gst_ppd_meta_dump_set_property;

  ppd_element_class_describe (element_class, "ppd meta dump", "Filter/Analyzer/Video",
      "Writes every ppd meta of every buffer as a "
      "JSON line",
      &sink_template, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_meta_dump_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_meta_dump_stop);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_ppd_meta_dump_transform_ip);
  trans_class->passthrough_on_same_caps = TRUE;
  trans_class->transform_ip_on_passthrough = TRUE;

  GST_DEBUG_CATEGORY_INIT (gst_ppd_meta_dump_debug, "ppdmetadump", 0,
      "ppd meta dump");
}

static void
gst_ppd_meta_dump_init (GstPpdMetaDump * self)
{
  ppd_properties_init (self);
  gst_base_transform_set_passthrough (GST_BASE_TRANSFORM (self), TRUE);
}
