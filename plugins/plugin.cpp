/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* The ppd plugin: personal driving diary elements. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <gst/gst.h>

#include "gstppdmetadump.h"
#include "gstppdsimsrc.h"
#include "gstppdodometry.h"
#include "gstppddetect.h"
#include "gstppdevents.h"
#include "gstppdtrack.h"
#include "gstppddiarysink.h"
#include "gstppdeventclips.h"
#include "gstppdoverlay.h"
#include "gstppdbin.h"
#include "gstppdsrc.h"
#ifdef PPD_HAVE_MQTT
#include "gstppdmqtt.h"
#endif

static gboolean
plugin_init (GstPlugin * plugin)
{
  gboolean ok = FALSE;

  ok |= GST_ELEMENT_REGISTER (ppdmetadump, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdsimsrc, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdodometry, plugin);
  ok |= GST_ELEMENT_REGISTER (ppddetect, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdevents, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdtrack, plugin);
  ok |= GST_ELEMENT_REGISTER (ppddiarysink, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdeventclips, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdoverlay, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdbin, plugin);
  ok |= GST_ELEMENT_REGISTER (ppdsrc, plugin);
#ifdef PPD_HAVE_MQTT
  ok |= GST_ELEMENT_REGISTER (ppdmqtt, plugin);
#endif
  return ok;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, ppd,
    "Personal driving diary: driving events from first-person video",
    plugin_init, PPD_VERSION, "LGPL", "ppd", "ppd")
