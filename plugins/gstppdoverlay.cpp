/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdoverlay
 * @title: ppdoverlay
 *
 * Draws what the ppd elements found onto the video, in place: the box of
 * every track (#PpdTracksMeta, from ppdtrack; on frames without tracks the
 * detections of #PpdObjectsMeta) with its class and track id, a short trail
 * of each track, a HUD with the ego speed and acceleration
 * (#PpdEgoMotionMeta), a small top-down map of the ego trajectory with the
 * tracked objects around it, and a banner for each event (#PpdEventMeta:
 * type, cause, confidence) for `event-hold` seconds after it was
 * recognised or last updated, at most `max-banners` of them stacked (the
 * latest). A trail breaks where its track's box jumps by more than its own
 * size, and a track out of the picture (empty box) is not drawn. Sizes follow the frame height (`scale` 1 is
 * the default look at any size).
 *
 * Works on 8-bit raw video in the formats of its caps (planar, semi-planar
 * and packed YUV, packed RGB, grey) without converting it: only the drawn
 * pixels are touched, in the frame's own format and colour matrix. The
 * element keeps a bounded history (the trails, the ego path, the events on
 * show), reset by a flush or a restart.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! ppdodometry ! ppddetect !
 *     ppdtrack ! ppdevents ! ppdoverlay trail-length=60 ! videoconvert ! autovideosink
 * ]| plays a drive with what ppd sees drawn on it.
 */
#include "gstppdoverlay.h"
#include "ppdcaps.h"
#include "ppdelement.h"
#include "ppdproperties.h"

#include "ppd/overlay/raster.hpp"
#include "ppd/overlay/scene.hpp"

#include <ppd/ppdmeta.h>

#include <gst/video/video.h>

#include <cmath>
#include <cstring>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_overlay_debug);
#define GST_CAT_DEFAULT gst_ppd_overlay_debug

#define DEFAULT_DRAW TRUE
#define DEFAULT_TRAIL_LENGTH 30
#define MAX_TRAIL_LENGTH 300
#define DEFAULT_EVENT_HOLD 5.0
#define DEFAULT_MAX_BANNERS 2
#define DEFAULT_MAP_RANGE 50.0
#define DEFAULT_SCALE 1.0

enum {
  PROP_0,
  PROP_DRAW_BOXES,
  PROP_DRAW_TRAILS,
  PROP_DRAW_HUD,
  PROP_DRAW_MAP,
  PROP_DRAW_EVENTS,
  PROP_TRAIL_LENGTH,
  PROP_EVENT_HOLD,
  PROP_MAX_BANNERS,
  PROP_MAP_RANGE,
  PROP_SCALE,
};

/* The drawing model and its history, and the reused per-frame input. */
struct OverlayState {
  ppd::overlay::Composer composer;
  ppd::overlay::Rasteriser rasteriser;
  ppd::overlay::FrameInput input;
  guint64 frames = 0;
};

struct _GstPpdOverlay {
  GstVideoFilter parent;

  /* properties, under the object lock */
  ppd::overlay::Options options;

  OverlayState *state;
};

G_DEFINE_TYPE (GstPpdOverlay, gst_ppd_overlay, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (ppdoverlay, "ppdoverlay", GST_RANK_NONE, GST_TYPE_PPD_OVERLAY);

/* 8-bit formats whose colour components each have their own byte. */
#define OVERLAY_CAPS "video/x-raw, format = (string) { I420, YV12, NV12, NV21, Y42B, Y444, " \
    "YUY2, UYVY, YVYU, AYUV, RGBA, BGRA, ARGB, ABGR, RGBx, BGRx, xRGB, xBGR, RGB, BGR, GRAY8 }, " \
    "width = (int) [ 16, 16384 ], height = (int) [ 16, 16384 ], framerate = (fraction) [ 0/1, MAX ]"

PPD_FILTER_PAD_TEMPLATES (OVERLAY_CAPS);

static void
reset_history (GstPpdOverlay * self)
{
  self->state->composer.reset ();
  self->state->frames = 0;
}

static gboolean
gst_ppd_overlay_stop (GstBaseTransform * trans)
{
  reset_history (GST_PPD_OVERLAY (trans));
  return TRUE;
}

static gboolean
gst_ppd_overlay_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  /* After a seek the trails and the path would join unrelated places. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP)
    reset_history (GST_PPD_OVERLAY (trans));
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_overlay_parent_class)->sink_event (trans, event);
}

/* Box coordinates far outside any frame are cut to where nothing overflows. */
static void
set_box (ppd::overlay::Box & b, gint x, gint y, gint w, gint h)
{
  const gint lim = 1 << 20;
  b.x = CLAMP (x, -lim, lim);
  b.y = CLAMP (y, -lim, lim);
  b.w = CLAMP (w, 0, 2 * lim);
  b.h = CLAMP (h, 0, 2 * lim);
}

/* A C enum field as the integer its producer wrote. Metas may come from any
 * C application, and loading a value outside the enum's range as the enum
 * is undefined behaviour in C++. */
template < typename E > static int
enum_int (const E & e)
{
  static_assert (sizeof (E) == sizeof (int), "a C enum is an int here");
  int v;
  std::memcpy (&v, &e, sizeof v);
  return v;
}

/* The metas of the buffer as the drawing model's input. */
static void
read_metas (GstPpdOverlay * self, GstBuffer * buffer, ppd::overlay::FrameInput & in)
{
  namespace ov = ppd::overlay;
  in.boxes.clear ();
  in.events.clear ();
  in.ego = ov::Ego ();

  const PpdEgoMotionMeta *ego = ppd_buffer_get_ego_motion_meta (buffer);
  if (ego) {
    in.ego.present = true;
    in.ego.valid = ego->valid;
    in.ego.x = ego->x;
    in.ego.z = ego->z;
    in.ego.yaw = std::isfinite (ego->yaw) ? ego->yaw : 0.0;
    in.ego.speed = ego->speed;
    in.ego.accel = ego->accel_long;
  }
  const PpdTracksMeta *tracks = ppd_buffer_get_tracks_meta (buffer);
  if (tracks) {
    for (guint i = 0; i < tracks->n_tracks; i++) {
      const PpdTrack & t = tracks->tracks[i];
      ov::Box b;
      b.id = t.id;
      b.tracked = true;
      b.cls = (ov::ObjectClass) CLAMP (enum_int (t.object_class), 0, 3);
      b.vehicle = (ov::VehicleType) CLAMP (enum_int (t.vehicle_type), 0, 3);
      set_box (b, t.x, t.y, t.w, t.h);
      b.score = t.score;
      b.state = (ov::TrackState) CLAMP (enum_int (t.state), 0, 2);
      b.ego_x = t.ego_x;
      b.ego_z = t.ego_z;
      b.has_ground = std::isfinite (t.ego_x) && std::isfinite (t.ego_z);
      in.boxes.push_back (b);
    }
  } else if (const PpdObjectsMeta *objects = ppd_buffer_get_objects_meta (buffer)) {
    for (guint i = 0; i < objects->n_objects; i++) {
      const PpdObject & o = objects->objects[i];
      ov::Box b;
      b.id = o.id;
      b.cls = (ov::ObjectClass) CLAMP (enum_int (o.object_class), 0, 3);
      b.vehicle = (ov::VehicleType) CLAMP (enum_int (o.vehicle_type), 0, 3);
      set_box (b, o.x, o.y, o.w, o.h);
      b.score = o.score;
      b.has_ground = o.has_ground;
      b.ego_x = o.has_ground ? o.ground_x : NAN;
      b.ego_z = o.has_ground ? o.ground_z : NAN;
      in.boxes.push_back (b);
    }
  }
  PpdEventMeta *events = ppd_buffer_get_event_meta (buffer);
  for (guint i = 0; events && i < events->n_events; i++) {
    const PpdEvent & e = events->events[i];
    ov::Event v;
    v.id = e.id;
    const gchar *name = ppd_event_get_event_type_name (&e);
    v.type = name ? name : "event";
    v.cause = (ov::ObjectClass) CLAMP ((int) e.cause, 0, 3);
    v.confidence = std::isfinite (e.confidence) ? e.confidence : 0.0;
    in.events.push_back (std::move (v));
  }
}

/* Where each colour component of the frame is, for the rasteriser. */
static ppd::overlay::Canvas
canvas_of (GstVideoFrame * frame)
{
  ppd::overlay::Canvas c;
  const GstVideoFormatInfo *finfo = frame->info.finfo;
  c.width = GST_VIDEO_FRAME_WIDTH (frame);
  c.height = GST_VIDEO_FRAME_HEIGHT (frame);
  c.yuv = GST_VIDEO_FORMAT_INFO_IS_YUV (finfo) || GST_VIDEO_FORMAT_INFO_IS_GRAY (finfo);
  c.n = GST_VIDEO_FORMAT_INFO_IS_GRAY (finfo) ? 1 : 3;
  for (int i = 0; i < c.n; i++) {
    c.comp[i].data = (uint8_t *) GST_VIDEO_FRAME_COMP_DATA (frame, i);
    c.comp[i].pixel_stride = GST_VIDEO_FRAME_COMP_PSTRIDE (frame, i);
    c.comp[i].stride = GST_VIDEO_FRAME_COMP_STRIDE (frame, i);
    c.comp[i].x_shift = GST_VIDEO_FORMAT_INFO_W_SUB (finfo, i);
    c.comp[i].y_shift = GST_VIDEO_FORMAT_INFO_H_SUB (finfo, i);
  }
  gdouble kr, kb;
  if (c.yuv && gst_video_color_matrix_get_Kr_Kb (frame->info.colorimetry.matrix, &kr, &kb)) {
    c.kr = kr;
    c.kb = kb;
  }
  c.full_range = frame->info.colorimetry.range == GST_VIDEO_COLOR_RANGE_0_255 ||
      GST_VIDEO_FORMAT_INFO_IS_GRAY (finfo);
  return c;
}

static GstFlowReturn
gst_ppd_overlay_transform_frame_ip (GstVideoFilter * filter, GstVideoFrame * frame)
{
  GstPpdOverlay *self = GST_PPD_OVERLAY (filter);
  GstBaseTransform *trans = GST_BASE_TRANSFORM (filter);
  OverlayState *st = self->state;
  const guint64 n = st->frames++;

  GST_OBJECT_LOCK (self);
  st->composer.setOptions (self->options);
  GST_OBJECT_UNLOCK (self);

  ppd::overlay::FrameInput & in = st->input;
  in.width = GST_VIDEO_FRAME_WIDTH (frame);
  in.height = GST_VIDEO_FRAME_HEIGHT (frame);
  const GstClockTime pts = GST_BUFFER_PTS (frame->buffer);
  const GstClockTime rt = GST_CLOCK_TIME_IS_VALID (pts) && trans->segment.format == GST_FORMAT_TIME ?
      gst_segment_to_running_time (&trans->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  /* Without timestamps, frames are taken as 30 per second. */
  in.time = GST_CLOCK_TIME_IS_VALID (rt) ? (double) rt / GST_SECOND : n / 30.0;
  read_metas (self, frame->buffer, in);

  const ppd::overlay::Scene & scene = st->composer.compose (in);
  st->rasteriser.draw (scene, canvas_of (frame));
  GST_LOG_OBJECT (self, "frame %" G_GUINT64_FORMAT ": %zu boxes, %zu primitives", n,
      in.boxes.size (), scene.prims.size ());
  return GST_FLOW_OK;
}

#define OVERLAY(member) PPD_MEMBER (GstPpdOverlay, member)
static const PpdProperty properties[] = {
  ppd_property_boolean (PROP_DRAW_BOXES, "draw-boxes", "Draw boxes",
      "Draw the box of every track (or detection) with its class and track id",
      OVERLAY (options.boxes), DEFAULT_DRAW),
  ppd_property_boolean (PROP_DRAW_TRAILS, "draw-trails", "Draw trails",
      "Draw the recent path of each track's foot point", OVERLAY (options.trails), DEFAULT_DRAW),
  ppd_property_boolean (PROP_DRAW_HUD, "draw-hud", "Draw HUD",
      "Draw the ego speed and acceleration (top left)", OVERLAY (options.hud), DEFAULT_DRAW),
  ppd_property_boolean (PROP_DRAW_MAP, "draw-map", "Draw map",
      "Draw a top-down map of the ego trajectory and the tracked objects (top right)",
      OVERLAY (options.map), DEFAULT_DRAW),
  ppd_property_boolean (PROP_DRAW_EVENTS, "draw-events", "Draw events",
      "Draw a banner for each recognised event (type, cause, confidence; bottom)",
      OVERLAY (options.events), DEFAULT_DRAW),
  ppd_property_number (PROP_TRAIL_LENGTH, "trail-length", "Trail length",
      "Frames of history in a track's trail",
      OVERLAY (options.trail_length), 1, MAX_TRAIL_LENGTH, DEFAULT_TRAIL_LENGTH),
  ppd_property_number (PROP_EVENT_HOLD, "event-hold", "Event hold",
      "Seconds an event's banner stays after the event was recognised or updated",
      OVERLAY (options.event_hold), 0.1, 600, DEFAULT_EVENT_HOLD),
  ppd_property_number (PROP_MAX_BANNERS, "max-banners", "Maximum banners",
      "Event banners stacked at once, the latest first (the others wait their turn)",
      OVERLAY (options.max_banners), 0, 6, DEFAULT_MAX_BANNERS),
  ppd_property_number (PROP_MAP_RANGE, "map-range", "Map range",
      "Metres ahead of the ego car the map shows",
      OVERLAY (options.map_range), 5, 2000, DEFAULT_MAP_RANGE),
  ppd_property_number (PROP_SCALE, "scale", "Scale",
      "Size of text, lines and panels relative to the default for the frame height",
      OVERLAY (options.scale), 0.25, 4, DEFAULT_SCALE),
};

static void
gst_ppd_overlay_class_init (GstPpdOverlayClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_PLAYING);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdOverlay::state >;

  ppd_element_class_describe (element_class, "ppd overlay", "Filter/Effect/Video",
      "Draws the ppd metas (boxes, trails, ego speed, map, events) onto the video",
      &sink_template, &src_template);

  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_overlay_stop);
  /* A refused format or size: say which and why before the upstream element
   * reports the failed negotiation. */
  ppd_caps_install_transform_query (trans_class);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_overlay_sink_event);
  filter_class->transform_frame_ip = GST_DEBUG_FUNCPTR (gst_ppd_overlay_transform_frame_ip);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_overlay_debug, "ppdoverlay", 0, "ppd overlay");
}

static void
gst_ppd_overlay_init (GstPpdOverlay * self)
{
  ppd_properties_init (self);
  self->state = new OverlayState ();
}
