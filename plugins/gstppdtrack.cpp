/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdtrack
 * @title: ppdtrack
 *
 * Tracks the road users ppddetect finds (Ryoo et al., section 6): one
 * hypothesis per object, detections matched to the predicted boxes greedily
 * (or optimally, `association`), and for an object the detector missed a
 * visual tracker built from its last detection — partition-based colour
 * histograms with the paper's likelihood (equation 5) for pedestrians, an
 * HSV template for vehicles. Every track's road position is filtered in the
 * drive frame (constant velocity) from the ground points, compensated with
 * the ego motion that ppdodometry attaches.
 *
 * Attaches a #PpdTracksMeta (and a GstVideoRegionOfInterestMeta per track)
 * to every frame, also to frames that carry no #PpdObjectsMeta (ppddetect
 * `interval`): there the tracks are predicted and searched for visually.
 * Positions and velocities are given in the ego frame and in the drive
 * frame; they are NaN for a track that has no road position yet. A track
 * that leaves the picture (a car being overtaken goes out at the side) stays
 * listed for `out-of-view-coast` seconds, state lost, with an empty box and
 * its predicted road position, which is what the events need.
 *
 * A confirmed track whose predicted box no detection overlaps enough is
 * matched again on the road alone (`reacquire-sigmas`): a car passing close
 * by shrinks and slides across the picture faster than its box prediction
 * follows, and without this it would come back under a new id — a second
 * car for the events.
 *
 * A detection whose road point is more than `max-range-ratio` times farther
 * or nearer than a track's predicted one never continues it, however well
 * their boxes overlap: HOG windows at other scale steps, or the next parked
 * car farther on, are other things.
 *
 * Without a #PpdEgoMotionMeta (no ppdodometry upstream) the ego frame is
 * taken for the drive frame, visual finds give no road positions, and a
 * warning says so once. The video passes through unchanged; only the
 * regions the visual trackers search are converted to colour.
 *
 * Predictions take the running time between frames, so dropped frames are
 * predicted over the real interval. Across a gap in the video — a `ppd-gap`
 * event (ppdsrc after a reconnection), or frames more than `max-gap` seconds
 * apart — nothing is predicted: the tracks start again with new ids.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! video/x-raw,format=I420 !
 *     ppdodometry ! ppddetect detector=dnn model=yolox_nano.onnx interval=2 ! ppdtrack !
 *     ppdmetadump location=tracks.jsonl ! fakesink
 * ]|
 */
#include "gstppdtrack.h"
#include "ppdcaps.h"
#include "ppdclock.h"
#include "ppdelement.h"
#include "ppdframe.h"
#include "ppdlibmeta.h"
#include "ppdproperties.h"

#include "ppd/track/road_user_tracker.hpp"

#include <ppd/ppdmeta.h>
#include <ppd/ppdmeta.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_track_debug);
#define GST_CAT_DEFAULT gst_ppd_track_debug

typedef enum {
  PPD_TRACK_ASSOCIATION_GREEDY,
  PPD_TRACK_ASSOCIATION_HUNGARIAN,
} PpdTrackAssociation;

#define DEFAULT_MIN_HITS 0
/* min-hits=0 (auto): HOG's false alarms come back frame after frame on
 * scenery (barriers, trees, facades) and three in a row confirmed them; four
 * cut the confirmed ids on the real clips from 42 to 32 (9 real cars) and
 * KITTI 00's from 192 to 131 (docs/tracking.md). Five did more (23, 91) but
 * left a 640x360 clip's car untracked (element-scene-cut). YOLOX's false
 * alarms rarely repeat, and more frames cost a rendered drive's car boxes. */
#define AUTO_MIN_HITS 3
#define AUTO_MIN_HITS_HOG 4
/* confirm-score=-1 (auto): HOG's score is the logistic of its SVM margin.
 * On the real clips its false alarms on scenery score a median 0.57-0.75
 * over their tracks' lives, the real cars 0.96-0.997: 0.9 cut the confirmed
 * ids per car there from 2.67 to 1.67, 0.8 to 2.22, 0.7 to 2.33. The
 * renderer's cars score lower (seed 780's overtaken car: 0.64 0.93 0.58
 * 0.68 in its first four frames), and 0.8 or 0.9 lost seed 780's overtaken
 * event: 0.7 (docs/tracking.md, session 18). YOLOX's scores are class
 * confidences of another scale (and its false alarms rarely repeat): off
 * for it. */
#define DEFAULT_CONFIRM_SCORE -1.0
#define AUTO_CONFIRM_SCORE_HOG 0.7
#define DEFAULT_MAX_AGE 30
#define DEFAULT_FLAT_VOTES 3
#define DEFAULT_ASSOCIATION PPD_TRACK_ASSOCIATION_GREEDY
#define DEFAULT_VISUAL_TRACKING TRUE
#define DEFAULT_BIRTH_SCORE 0.5
#define DEFAULT_OUT_OF_VIEW_COAST 2.5
#define DEFAULT_MAX_GAP 2.0
#define DEFAULT_REACQUIRE_SIGMAS 3.0
#define DEFAULT_MAX_RANGE_RATIO 1.5

enum {
  PROP_0,
  PROP_MIN_HITS,
  PROP_MAX_AGE,
  PROP_ASSOCIATION,
  PROP_VISUAL_TRACKING,
  PROP_BIRTH_SCORE,
  PROP_OUT_OF_VIEW_COAST,
  PROP_MAX_GAP,
  PROP_REACQUIRE_SIGMAS,
  PROP_MAX_RANGE_RATIO,
  PROP_CONFIRM_SCORE,
  PROP_FLAT_VOTES,
};

static GType
ppd_track_association_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {PPD_TRACK_ASSOCIATION_GREEDY,
        "Best pair first, as the paper does", "greedy"},
    {PPD_TRACK_ASSOCIATION_HUNGARIAN,
        "The optimal assignment (Hungarian)", "hungarian"},
    {0, NULL, NULL}
  };
  return ppd_enum_type_once (&type, "PpdTrackAssociation", values);
}

/* What the element keeps while running. */
struct TrackState {
  std::unique_ptr<ppd::track::RoadUserTracker> tracker;
  std::vector<ppd::det::Detection> detections;  /* reused */
  guint64 id_base = 0;      /* ids of earlier tracker runs (after a reset) come below */
  guint64 max_id = 0;       /* highest id handed out */
  PpdClock clock;
  guint64 frames = 0;
  bool warned_no_ego = false, warned_empty_box = false;
  PpdFrameScratch scratch;  /* conversions of regions, reused */
  /* What min-hits=0 and confirm-score=-1 choose, by the detector once its
   * name is seen (until then 0 and -1). */
  int auto_min_hits = 0;
  float auto_confirm_score = -1;
};

struct _GstPpdTrack {
  GstVideoFilter parent;

  /* properties, under the object lock */
  guint min_hits, max_age;
  PpdTrackAssociation association;
  gboolean visual_tracking;
  gdouble birth_score;
  gdouble out_of_view_coast;
  gdouble max_gap;
  gdouble reacquire_sigmas;
  gdouble max_range_ratio;
  gdouble confirm_score;
  guint flat_votes;

  TrackState *state;
};

G_DEFINE_TYPE (GstPpdTrack, gst_ppd_track, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (ppdtrack, "ppdtrack", GST_RANK_NONE, GST_TYPE_PPD_TRACK);

#define TRACK_CAPS "video/x-raw, format = (string) { I420, NV12, GRAY8, BGR, RGB, " \
    "BGRx, BGRA, RGBx, RGBA }, width = (int) [ 64, 8192 ], height = (int) [ 48, 8192 ], " \
    "framerate = (fraction) [ 0/1, MAX ]"

PPD_FILTER_PAD_TEMPLATES (TRACK_CAPS);

/* A new tracker run; ids go on from the last run's so that they stay
 * unique within the drive. */
static void
restart (GstPpdTrack * self, TrackState * st)
{
  ppd::track::RoadUserTrackerParams p;
  GST_OBJECT_LOCK (self);
  p.tracker.min_hits = self->min_hits ? int (self->min_hits) :
      st->auto_min_hits ? st->auto_min_hits : AUTO_MIN_HITS;
  p.tracker.max_age = int (self->max_age);
  p.tracker.method = self->association == PPD_TRACK_ASSOCIATION_HUNGARIAN ?
      ppd::track::AssignmentMethod::Hungarian : ppd::track::AssignmentMethod::Greedy;
  p.tracker.birth_score = float (self->birth_score);
  p.tracker.coast_out_of_view = self->out_of_view_coast;
  p.tracker.reacquire_sigmas = self->reacquire_sigmas;
  p.tracker.max_range_ratio = self->max_range_ratio;
  p.tracker.confirm_score = self->confirm_score >= 0 ? float (self->confirm_score) :
      std::max (st->auto_confirm_score, 0.0f);
  p.visual = self->visual_tracking;
  p.flat_votes = int (self->flat_votes);
  GST_OBJECT_UNLOCK (self);
  st->tracker = std::make_unique<ppd::track::RoadUserTracker>(p);
  st->id_base = st->max_id;
}

static gboolean
gst_ppd_track_start (GstBaseTransform * trans)
{
  GstPpdTrack *self = GST_PPD_TRACK (trans);
  auto *st = new TrackState ();
  restart (self, st);
  GST_INFO_OBJECT (self, "min-hits %d, max-age %d, visual tracking %s",
      st->tracker->params ().tracker.min_hits, st->tracker->params ().tracker.max_age,
      st->tracker->params ().visual ? "on" : "off");
  delete self->state;
  self->state = st;
  return TRUE;
}

static gboolean
gst_ppd_track_stop (GstBaseTransform * trans)
{
  GstPpdTrack *self = GST_PPD_TRACK (trans);
  if (self->state && self->state->tracker) {
    const ppd::track::VisualStats & v = self->state->tracker->visualStats ();
    GST_INFO_OBJECT (self, "visual: %ld searches, %ld finds; flatness: %ld verdicts, "
        "%ld flat, %ld upright, %ld tracks suppressed", v.searches, v.finds, v.flat_tests,
        v.flat, v.upright, v.flat_suppressed);
  }
  delete self->state;
  self->state = NULL;
  return TRUE;
}

/* A new frame size: the tracks' boxes mean nothing in the new pixels. */
static gboolean
gst_ppd_track_set_info (GstVideoFilter * filter, GstCaps * incaps,
    GstVideoInfo * in_info, GstCaps * outcaps, GstVideoInfo * out_info)
{
  GstPpdTrack *self = GST_PPD_TRACK (filter);
  TrackState *st = self->state;
  const bool resized = filter->in_info.width != 0 &&
      (filter->in_info.width != in_info->width || filter->in_info.height != in_info->height);
  if (st && resized && !st->tracker->tracker ().tracks ().empty ()) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("The frame size changed from %dx%d to %dx%d: tracks start again with new ids.",
            filter->in_info.width, filter->in_info.height, in_info->width, in_info->height),
        (NULL));
    restart (self, st);
  }
  return TRUE;
}

static gboolean
gst_ppd_track_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstPpdTrack *self = GST_PPD_TRACK (trans);
  if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP && self->state) {
    GST_DEBUG_OBJECT (self, "flushed: tracks start again");
    restart (self, self->state);
  }
  if (self->state)
    ppd_clock_sink_event (self->state->clock, event);
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_track_parent_class)->sink_event (trans, event);
}

/* The frame's pixels for the visual trackers, converting only the regions
 * asked for (ppdframe.h). */
class VideoFrameRegions : public ppd::track::FrameRegions {
 public:
  VideoFrameRegions (GstVideoFrame * frame, TrackState * st) : frame_ (frame), st_ (st) {}
  cv::Size size () const override
  {
    return cv::Size (GST_VIDEO_FRAME_WIDTH (frame_), GST_VIDEO_FRAME_HEIGHT (frame_));
  }
  cv::Mat bgr (const cv::Rect & r) override { return ppd_frame_bgr (frame_, r, st_->scratch); }
  void grey (const cv::Rect & r, cv::Mat & out) override
  {
    /* The luma plane as it is: no colour conversion. */
    if (ppd_frame_has_luma (frame_))
      ppd_frame_luma (frame_, st_->scratch) (r).copyTo (out);
    else
      ppd::track::FrameRegions::grey (r, out);
  }

 private:
  GstVideoFrame *frame_;
  TrackState *st_;
};

static GstFlowReturn
gst_ppd_track_transform_frame_ip (GstVideoFilter * filter, GstVideoFrame * frame)
{
  GstPpdTrack *self = GST_PPD_TRACK (filter);
  TrackState *st = self->state;
  GstBuffer *buf = frame->buffer;

  if (!st)
    return GST_FLOW_NOT_NEGOTIATED;
  const int w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);

  /* The ego pose and the road, as ppdodometry gave them. */
  ppd::track::EgoPose pose;
  ppd::GroundPlane road;
  const PpdEgoMotionMeta *ego = ppd_buffer_get_ego_motion_meta (buf);
  const bool have_road = ppd_lib_road (ego, w, h, road);
  if (ego) {
    pose = ppd_lib_ego_pose (*ego);
  } else if (!st->warned_no_ego) {
    st->warned_no_ego = true;
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("No ego motion on the video (put ppdodometry before ppddetect): tracking "
            "in the ego frame, without compensating the car's own motion."), (NULL));
  }

  /* This frame's detections, if the detector ran on it. */
  PpdObjectsMeta *objects = ppd_buffer_get_objects_meta (buf);
  st->detections.clear ();
  int empty = 0;
  for (const PpdObject & o : ppd::meta::objects (objects)) {
    empty += o.w <= 0 || o.h <= 0;
    st->detections.push_back (ppd_lib_detection (o));
    const gchar *name = st->auto_min_hits ? NULL : ppd_object_get_detector_name (&o);
    if (name) {
      const bool hog = g_str_has_prefix (name, "hog");
      st->auto_min_hits = hog ? AUTO_MIN_HITS_HOG : AUTO_MIN_HITS;
      st->auto_confirm_score = hog ? AUTO_CONFIRM_SCORE_HOG : 0;
      GST_OBJECT_LOCK (self);
      const bool auto_hits = self->min_hits == 0, auto_score = self->confirm_score < 0;
      GST_OBJECT_UNLOCK (self);
      if (auto_hits)
        st->tracker->setMinHits (st->auto_min_hits);
      if (auto_score)
        st->tracker->setConfirmScore (st->auto_confirm_score);
      GST_INFO_OBJECT (self, "detector %s: min-hits %d, confirm-score %.2f", name,
          st->tracker->params ().tracker.min_hits, st->tracker->params ().tracker.confirm_score);
    }
  }
  if (empty && !st->warned_empty_box) {
    st->warned_empty_box = true;
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("%d detection(s) with an empty box: ignored.", empty),
        ("first on frame %" G_GUINT64_FORMAT, st->frames));
  }

  /* Time that went back, or a gap: the tracks start again (ppdclock.h). */
  GST_OBJECT_LOCK (self);
  st->clock.clock.setMaxGap (self->max_gap);
  GST_OBJECT_UNLOCK (self);
  const ppd::FrameTime ft = ppd_clock_frame (st->clock, GST_ELEMENT (self),
      &GST_BASE_TRANSFORM (self)->segment, buf, "tracks start again with new ids");
  const double t = ft.t;
  if (ft.backwards) {
    restart (self, st);
  } else if (ft.gap) {
    GST_INFO_OBJECT (self, "gap of %.3f s: tracks start again with new ids", ft.dt);
    restart (self, st);
  }
  st->frames++;

  VideoFrameRegions regions (frame, st);
  const std::vector<ppd::track::TrackedObject> *report;
  const long suppressed = st->tracker->visualStats ().flat_suppressed;
  try {
    report = &st->tracker->update (t, objects ? &st->detections : nullptr, &regions,
        ego ? &pose : nullptr, have_road ? &road : nullptr);
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Tracking failed."), ("%s", e.what ()));
    return GST_FLOW_ERROR;
  }
  if (st->tracker->visualStats ().flat_suppressed > suppressed)
    GST_DEBUG_OBJECT (self, "frame %" G_GUINT64_FORMAT ": %ld track(s) judged flat on the road, "
        "no longer reported", st->frames, st->tracker->visualStats ().flat_suppressed - suppressed);

  PpdTracksMeta *meta = ppd_buffer_add_tracks_meta (buf);
  for (const ppd::track::TrackedObject & o : *report) {
    const PpdTrack tr = ppd_meta_track (o, st->id_base);
    st->max_id = std::max (st->max_id, tr.id);
    ppd_tracks_meta_add_track (meta, &tr);
  }
  ppd_buffer_add_tracks_roi_metas (buf, meta);
  GST_LOG_OBJECT (self, "%s frame: %zu track(s) reported, %zu held",
      objects ? "detected" : "undetected", report->size (),
      st->tracker->tracker ().tracks ().size ());
  return GST_FLOW_OK;
}

#define TRACK(member) PPD_MEMBER (GstPpdTrack, member)
static const PpdProperty properties[] = {
  ppd_property_number (PROP_MIN_HITS, "min-hits", "Min hits",
      "Detections in a row (on frames the detector ran on) that confirm a track; "
      "0: by the detector (4 for HOG, whose false alarms repeat, else 3)",
      TRACK (min_hits), 0, 100, DEFAULT_MIN_HITS),
  ppd_property_number (PROP_MAX_AGE, "max-age", "Max age",
      "Searched frames in a row a confirmed track may be missed by the detector "
      "and the visual tracker before it is removed", TRACK (max_age), 0, 10000, DEFAULT_MAX_AGE),
  ppd_property_enum (PROP_ASSOCIATION, "association", "Association",
      "How detections are matched to tracks",
      TRACK (association), ppd_track_association_get_type, DEFAULT_ASSOCIATION),
  ppd_property_boolean (PROP_VISUAL_TRACKING, "visual-tracking", "Visual tracking",
      "Search for tracks the detector missed by their appearance (pedestrians: "
      "partition histograms, vehicles: HSV template)",
      TRACK (visual_tracking), DEFAULT_VISUAL_TRACKING),
  ppd_property_number (PROP_BIRTH_SCORE, "birth-score", "Birth score",
      "Lowest detection score that starts a track (weaker detections still "
      "feed existing tracks); in the detector's score scale",
      TRACK (birth_score), 0, 1, DEFAULT_BIRTH_SCORE),
  ppd_property_number (PROP_OUT_OF_VIEW_COAST, "out-of-view-coast", "Out-of-view coast",
      "Seconds a track that left the picture (a car passed beside and "
      "behind) is still reported from its road filter, with an empty box; "
      "0: not at all", TRACK (out_of_view_coast), 0, 10, DEFAULT_OUT_OF_VIEW_COAST),
  ppd_property_number (PROP_MAX_GAP, "max-gap", "Maximum gap",
      "Seconds between two frames above which the tracks are not predicted "
      "across (a gap in the video) but start again with new ids",
      TRACK (max_gap), 0.01, 3600, DEFAULT_MAX_GAP).with_flags (PPD_PROPERTY_PLAYING),
  ppd_property_number (PROP_REACQUIRE_SIGMAS, "reacquire-sigmas", "Re-acquisition gate",
      "A confirmed track no detection overlaps enough takes an unmatched "
      "detection of its class this many standard deviations or fewer from "
      "its road filter's prediction (a car passing close by outruns its box "
      "prediction), instead of the detection starting a new track; 0: off",
      TRACK (reacquire_sigmas), 0, 100, DEFAULT_REACQUIRE_SIGMAS),
  ppd_property_number (PROP_MAX_RANGE_RATIO, "max-range-ratio", "Range gate",
      "A detection whose road point is more than this many times farther "
      "or nearer than a track's predicted one never continues the track "
      "(another object its box overlaps); 0: off",
      TRACK (max_range_ratio), 0, 100, DEFAULT_MAX_RANGE_RATIO),
  ppd_property_number (PROP_CONFIRM_SCORE, "confirm-score", "Confirmation score",
      "A run of min-hits detections confirms a vehicle track only if they score "
      "this on average (their log-odds summed; weaker runs need more "
      "detections in a row): a detector's false alarms come back but "
      "weakly. For probability-like scores; 0: off; -1: by the detector "
      "(0.7 for HOG, else off)", TRACK (confirm_score), -1, 0.999, DEFAULT_CONFIRM_SCORE),
  ppd_property_number (PROP_FLAT_VOTES, "flat-votes", "Flatness votes",
      "A track whose pixels moved as the road's do (a detector's window on "
      "the asphalt, not an object standing on it) this many times more "
      "than as an upright object's is no longer reported; needs ego motion. "
      "0: off", TRACK (flat_votes), 0, 100, DEFAULT_FLAT_VOTES),
};

static void
gst_ppd_track_class_init (GstPpdTrackClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdTrack::state >;

  ppd_element_class_describe (element_class, "ppd road-user tracker", "Filter/Analyzer/Video",
      "Tracks detected pedestrians and vehicles and attaches PpdTracksMeta with "
      "their positions and velocities on the road",
      &sink_template, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_track_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_track_stop);
  /* A refused format or size: say which and why before the upstream element
   * reports the failed negotiation. */
  ppd_caps_install_transform_query (trans_class);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_track_sink_event);
  filter_class->set_info = GST_DEBUG_FUNCPTR (gst_ppd_track_set_info);
  filter_class->transform_frame_ip = GST_DEBUG_FUNCPTR (gst_ppd_track_transform_frame_ip);

  gst_type_mark_as_plugin_api (ppd_track_association_get_type (), (GstPluginAPIFlags) 0);
  GST_DEBUG_CATEGORY_INIT (gst_ppd_track_debug, "ppdtrack", 0, "ppd road-user tracker");
}

static void
gst_ppd_track_init (GstPpdTrack * self)
{
  ppd_properties_init (self);
}
