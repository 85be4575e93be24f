/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdbin
 * @title: ppdbin
 *
 * The whole ppd analysis as one element: `videoconvert ! ppdodometry !
 * ppddetect ! ppdtrack ! ppdevents`, and with `overlay=true` a ppdoverlay
 * after them. Buffers leave with every ppd meta (#PpdEgoMotionMeta,
 * #PpdObjectsMeta, #PpdTracksMeta, #PpdEventMeta) and the `ppd-event`
 * messages of ppdevents are posted as usual, so an application adds one
 * element, and a player takes it as its video filter.
 *
 * The sink pad takes any raw video: the videoconvert inside converts only
 * when the decoder's format is not one the analysis reads (I420, NV12,
 * GRAY8), so a decoder's I420 or NV12 goes through untouched.
 *
 * The properties a user sets most are those of the children, under these
 * names: the calibration (`calibration`, `fx`, `fy`, `cx`, `cy`, `hfov`,
 * `camera-height`, `camera-pitch`, `ground-calibration` of ppdodometry), the
 * detector (`detector`, `detector-model`, `detector-config`,
 * `vehicle-model`, `detect-interval`, `detect-max-interval`,
 * `detector-input-size`, `detect-threads`: ppddetect's `detector`, `model`,
 * `config`, `vehicle-model`, `interval`, `max-interval`, `model-input-size`,
 * `threads`;
 * `detect-interval=0` detects on a thread of its own, as often as it keeps
 * up, which a player wants with YOLOX, best at `detector-input-size=320`,
 * docs/detection.md), ppdtrack's `birth-score` as
 * `track-birth-score` (0.3 suits YOLOX), the events model (`events-model`,
 * `events-threshold`: ppdevents' `model`, `threshold`) and `overlay`. Each
 * has its child's range and default; the children are reachable by name
 * (`odometry`, `detect`, `track`, `events`, `overlay`) for the rest.
 *
 * ## Example launch lines
 * |[
 * gst-play-1.0 --videofilter="ppdbin overlay=true fx=1108.5 fy=1108.5" drive.mp4
 * ]| plays a drive with what ppd sees drawn on it.
 * |[
 * gst-launch-1.0 playbin uri=file:///path/drive.mp4 video-filter=ppdbin video-sink=fakesink
 * ]| runs the analysis at the pace of playback.
 */
#include "gstppdbin.h"

#include "gstppddetect.h"
#include "gstppdevents.h"
#include "gstppdodometry.h"
#include "gstppdoverlay.h"
#include "gstppdtrack.h"
#include "ppdelement.h"

GST_DEBUG_CATEGORY_STATIC (gst_ppd_bin_debug);
#define GST_CAT_DEFAULT gst_ppd_bin_debug

#define DEFAULT_OVERLAY FALSE

enum Child {
  CHILD_ODOMETRY,
  CHILD_DETECT,
  CHILD_TRACK,
  CHILD_EVENTS,
  CHILD_OVERLAY,
  N_CHILDREN
};

static const char *const child_factories[N_CHILDREN] = {
  "ppdodometry", "ppddetect", "ppdtrack", "ppdevents", "ppdoverlay"
};
static const char *const child_names[N_CHILDREN] = {
  "odometry", "detect", "track", "events", "overlay"
};

/* A property of the bin that is a child's property. */
struct Proxy {
  const char *name;
  Child child;
  const char *child_property;
};

static const Proxy proxies[] = {
  {"calibration", CHILD_ODOMETRY, "calibration"},
  {"fx", CHILD_ODOMETRY, "fx"},
  {"fy", CHILD_ODOMETRY, "fy"},
  {"cx", CHILD_ODOMETRY, "cx"},
  {"cy", CHILD_ODOMETRY, "cy"},
  {"hfov", CHILD_ODOMETRY, "hfov"},
  {"camera-height", CHILD_ODOMETRY, "camera-height"},
  {"camera-pitch", CHILD_ODOMETRY, "camera-pitch"},
  {"ground-calibration", CHILD_ODOMETRY, "ground-calibration"},
  {"detector", CHILD_DETECT, "detector"},
  {"detector-model", CHILD_DETECT, "model"},
  {"detector-config", CHILD_DETECT, "config"},
  {"vehicle-model", CHILD_DETECT, "vehicle-model"},
  {"detect-interval", CHILD_DETECT, "interval"},
  {"detect-max-interval", CHILD_DETECT, "max-interval"},
  {"detector-input-size", CHILD_DETECT, "model-input-size"},
  {"detect-threads", CHILD_DETECT, "threads"},
  {"track-birth-score", CHILD_TRACK, "birth-score"},
  {"events-model", CHILD_EVENTS, "model"},
  {"events-threshold", CHILD_EVENTS, "threshold"},
};
#define N_PROXIES G_N_ELEMENTS (proxies)

/* Property ids: 1..N_PROXIES are the proxies, then ours. */
#define PROP_OVERLAY (N_PROXIES + 1)

struct _GstPpdBin {
  GstBin parent;

  GstElement *convert;
  GstElement *children[N_CHILDREN];  /* a reference of ours on each */
  GstPad *srcpad;
  gboolean overlay;  /* under the object lock */
};

G_DEFINE_TYPE (GstPpdBin, gst_ppd_bin, GST_TYPE_BIN);
GST_ELEMENT_REGISTER_DEFINE (ppdbin, "ppdbin", GST_RANK_NONE, GST_TYPE_PPD_BIN);

PPD_FILTER_PAD_TEMPLATES ("video/x-raw");

/* The same property as `s` under another name (range, default, nick and
 * blurb of the child's). */
static GParamSpec *
proxy_pspec (const char *name, GParamSpec * s)
{
  const GParamFlags f = (GParamFlags) (G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
      GST_PARAM_MUTABLE_READY);
  const char *nick = g_param_spec_get_nick (s), *blurb = g_param_spec_get_blurb (s);
  if (G_IS_PARAM_SPEC_DOUBLE (s)) {
    const GParamSpecDouble *d = G_PARAM_SPEC_DOUBLE (s);
    return g_param_spec_double (name, nick, blurb, d->minimum, d->maximum, d->default_value, f);
  }
  if (G_IS_PARAM_SPEC_UINT (s)) {
    const GParamSpecUInt *u = G_PARAM_SPEC_UINT (s);
    return g_param_spec_uint (name, nick, blurb, u->minimum, u->maximum, u->default_value, f);
  }
  if (G_IS_PARAM_SPEC_INT (s)) {
    const GParamSpecInt *i = G_PARAM_SPEC_INT (s);
    return g_param_spec_int (name, nick, blurb, i->minimum, i->maximum, i->default_value, f);
  }
  if (G_IS_PARAM_SPEC_BOOLEAN (s))
    return g_param_spec_boolean (name, nick, blurb, G_PARAM_SPEC_BOOLEAN (s)->default_value, f);
  if (G_IS_PARAM_SPEC_STRING (s))
    return g_param_spec_string (name, nick, blurb, G_PARAM_SPEC_STRING (s)->default_value, f);
  if (G_IS_PARAM_SPEC_ENUM (s))
    return g_param_spec_enum (name, nick, blurb, s->value_type,
        G_PARAM_SPEC_ENUM (s)->default_value, f);
  g_error ("ppdbin: no proxy for property %s of type %s", s->name, G_PARAM_SPEC_TYPE_NAME (s));
  return NULL;
}

/* Puts ppdoverlay after ppdevents, or takes it out; the bin is stopped. */
static void
apply_overlay (GstPpdBin * self, gboolean on)
{
  GstElement *events = self->children[CHILD_EVENTS];
  GstElement *overlay = self->children[CHILD_OVERLAY];
  const gboolean inside = GST_OBJECT_PARENT (overlay) == GST_OBJECT (self);
  if (on == inside)
    return;
  /* ppdevents' src pad is linked to the ghost pad while it is its target. */
  gst_ghost_pad_set_target (GST_GHOST_PAD (self->srcpad), NULL);
  if (on) {
    gst_bin_add (GST_BIN (self), overlay);
    if (!gst_element_link (events, overlay))
      GST_ERROR_OBJECT (self, "cannot link ppdevents to ppdoverlay");
  } else {
    gst_element_unlink (events, overlay);
    gst_bin_remove (GST_BIN (self), overlay);
  }
  GstPad *target = gst_element_get_static_pad (on ? overlay : events, "src");
  if (!gst_ghost_pad_set_target (GST_GHOST_PAD (self->srcpad), target))
    GST_ERROR_OBJECT (self, "cannot make %s:src the bin's src pad", GST_OBJECT_NAME (on ? overlay : events));
  gst_object_unref (target);
  GST_DEBUG_OBJECT (self, "overlay %s", on ? "on" : "off");
}

static void
gst_ppd_bin_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstPpdBin *self = GST_PPD_BIN (object);

  if (prop_id >= 1 && prop_id <= N_PROXIES) {
    const Proxy & p = proxies[prop_id - 1];
    g_object_set_property (G_OBJECT (self->children[p.child]), p.child_property, value);
  } else if (prop_id == PROP_OVERLAY) {
    const gboolean on = g_value_get_boolean (value);
    GST_OBJECT_LOCK (self);
    const GstState state = GST_STATE (self), pending = GST_STATE_PENDING (self);
    GST_OBJECT_UNLOCK (self);
    if (state > GST_STATE_READY || pending > GST_STATE_READY) {
      g_warning ("ppdbin: overlay can be changed only in the NULL or READY state");
      return;
    }
    GST_OBJECT_LOCK (self);
    self->overlay = on;
    GST_OBJECT_UNLOCK (self);
    apply_overlay (self, on);
  } else {
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
  }
}

static void
gst_ppd_bin_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstPpdBin *self = GST_PPD_BIN (object);

  if (prop_id >= 1 && prop_id <= N_PROXIES) {
    const Proxy & p = proxies[prop_id - 1];
    g_object_get_property (G_OBJECT (self->children[p.child]), p.child_property, value);
  } else if (prop_id == PROP_OVERLAY) {
    GST_OBJECT_LOCK (self);
    g_value_set_boolean (value, self->overlay);
    GST_OBJECT_UNLOCK (self);
  } else {
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
  }
}

static void
gst_ppd_bin_dispose (GObject * object)
{
  GstPpdBin *self = GST_PPD_BIN (object);
  for (GstElement *& c : self->children)
    gst_clear_object (&c);
  G_OBJECT_CLASS (gst_ppd_bin_parent_class)->dispose (object);
}

static GType
child_type (Child c)
{
  switch (c) {
    case CHILD_ODOMETRY:
      return GST_TYPE_PPD_ODOMETRY;
    case CHILD_DETECT:
      return GST_TYPE_PPD_DETECT;
    case CHILD_TRACK:
      return GST_TYPE_PPD_TRACK;
    case CHILD_EVENTS:
      return GST_TYPE_PPD_EVENTS;
    default:
      return GST_TYPE_PPD_OVERLAY;
  }
}

static void
gst_ppd_bin_class_init (GstPpdBinClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  gobject_class->set_property = gst_ppd_bin_set_property;
  gobject_class->get_property = gst_ppd_bin_get_property;
  gobject_class->dispose = gst_ppd_bin_dispose;

  for (guint i = 0; i < N_PROXIES; i++) {
    /* The children's classes stay referenced: their pspecs' strings are ours. */
    GObjectClass *child_class = G_OBJECT_CLASS (g_type_class_ref (child_type (proxies[i].child)));
    GParamSpec *s = g_object_class_find_property (child_class, proxies[i].child_property);
    g_assert (s != NULL);
    g_object_class_install_property (gobject_class, i + 1, proxy_pspec (proxies[i].name, s));
  }
  g_object_class_install_property (gobject_class, PROP_OVERLAY,
      g_param_spec_boolean ("overlay", "Overlay",
          "Draw the analysis onto the video with a ppdoverlay after ppdevents "
          "(set in the NULL or READY state)", DEFAULT_OVERLAY,
          (GParamFlags) (G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY)));

  ppd_element_class_describe (element_class, "ppd analysis bin", "Filter/Analyzer/Video",
      "Visual odometry, detection, tracking and driving events (and optionally the "
      "overlay) in one element",
      &sink_template, &src_template);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_bin_debug, "ppdbin", 0, "ppd analysis bin");
}

static void
gst_ppd_bin_init (GstPpdBin * self)
{
  GstBin *bin = GST_BIN (self);
  self->overlay = DEFAULT_OVERLAY;
  self->convert = gst_element_factory_make ("videoconvert", "convert");
  for (int i = 0; i < N_CHILDREN; i++) {
    self->children[i] = gst_element_factory_make (child_factories[i], child_names[i]);
    g_assert (self->children[i] != NULL);
    gst_object_ref_sink (self->children[i]);
  }
  if (!self->convert) {
    /* Without videoconvert (gst-plugins-base missing) the chain still
     * works for the formats the children read. */
    GST_WARNING_OBJECT (self, "no videoconvert: the input must be I420, NV12 or GRAY8");
    self->convert = gst_element_factory_make ("identity", "convert");
  }
  gst_bin_add (bin, self->convert);
  GstElement *prev = self->convert;
  for (int i = 0; i < CHILD_OVERLAY; i++) {
    gst_bin_add (bin, self->children[i]);
    gst_element_link (prev, self->children[i]);
    prev = self->children[i];
  }

  GstPad *sink = gst_element_get_static_pad (self->convert, "sink");
  GstPad *ghost = gst_ghost_pad_new_from_template ("sink", sink,
      gst_element_class_get_pad_template (GST_ELEMENT_GET_CLASS (self), "sink"));
  gst_object_unref (sink);
  gst_element_add_pad (GST_ELEMENT (self), ghost);

  GstPad *src = gst_element_get_static_pad (self->children[CHILD_EVENTS], "src");
  self->srcpad = gst_ghost_pad_new_from_template ("src", src,
      gst_element_class_get_pad_template (GST_ELEMENT_GET_CLASS (self), "src"));
  gst_object_unref (src);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);
}
