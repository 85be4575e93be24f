/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdodometry
 * @title: ppdodometry
 *
 * Monocular visual odometry (Ryoo et al., section 4.1) and the ground-plane
 * homography (4.2): attaches a #PpdEgoMotionMeta to every buffer with the
 * camera car's pose since the start of the stream (x, z, yaw), its speed,
 * accelerations and yaw rate, and the image-to-road homography. Reads the
 * luma plane of GRAY8 and YUV video directly, without a colour conversion.
 * Rates come from buffer timestamps, so dropped frames keep speeds right.
 * Frames more than `max-gap` seconds apart, or a `ppd-gap` event (ppdsrc
 * sends one after a reconnection), are a gap in the video: the motion is
 * measured again from the frame after it, from the pose before it, rather
 * than over the gap.
 *
 * A scene cut (an edited video whose picture jumps to another shot: a cut
 * to a zoomed replay, two clips spliced together) is such a gap too, when
 * `detect-cuts` is on: the element compares each frame's luma with the one
 * before (ppd::odo::SceneCutDetector, blind to exposure changes) and, at a
 * cut, measures again from the frame after it, sends a `ppd-gap` event with
 * the reason "scene cut" downstream before that frame (so that ppdtrack
 * ends its tracks, ppdevents its events and ppddiarysink records the gap)
 * and posts the same structure as an element message.
 *
 * `calibration` takes a KITTI calib.txt or the YAML file OpenCV's camera
 * calibration writes (`camera_matrix`, `image_width`, `image_height`; scaled
 * when the video has another size).
 *
 * The ground homography in the meta maps pixels to the road. By default it
 * comes from the intrinsics, `camera-height` and the camera's pitch to the road,
 * which the element learns from the direction of travel (starting from
 * `camera-pitch`); `ground-calibration` instead takes the file
 * ppd-calibrate-ground writes from points measured on the road.
 *
 * Without a calibration (`calibration`, or `fx` and `fy`) the camera starts
 * as a 60 degree horizontal field of view, 1.4 m above the road, and a warning
 * says so. With `self-calibrate` (the default) the element then learns from
 * the video what was not given (ppd::odo::SelfCalibration): the focal length
 * while the car turns, the height from the lane width (3.6 m), the pitch
 * from the lane lines' vanishing point or the direction of travel; and moves
 * the odometry to it no faster than a 0.4 m/s² change of speed would show.
 * It posts what it knows as an element message `ppd-camera`, every 2 s of
 * video while the estimate moves and once more at EOS (`final` TRUE):
 * `width`, `height`, `fx`, `fy`, `cx`, `cy` (px), `focal-sigma` (relative,
 * one sigma), `focal-from` ("given", "turns" or "prior"), `camera-height`
 * (m), `camera-height-sigma`, `camera-height-from` ("given", "lane-width",
 * "prior"), `camera-pitch` (degrees, positive down), `camera-pitch-sigma`,
 * `camera-pitch-from` ("lane-lines", "travel", "prior"), `horizon-row` (px),
 * `turned` (degrees of turning measured), `lane-views`, `working-fx` and
 * `working-camera-height` (what the odometry uses now) and `video-time` (s).
 * `ppd-record --save-calibration FILE` writes the last one as a calibration
 * file that `calibration` reads back (with `camera_height` and
 * `camera_pitch_deg`, used unless `camera-height` or `camera-pitch` is set).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 multifilesrc location=image_0/%06d.png caps=image/png,framerate=10/1 ! pngdec !
 *     ppdodometry calibration=calib.txt camera-height=1.65 ! ppdmetadump location=ego.jsonl ! fakesink
 * ]| runs the odometry over a KITTI sequence.
 */
#include "gstppdodometry.h"
#include "ppdcaps.h"
#include "ppdclock.h"
#include "ppdlibmeta.h"
#include "ppdelement.h"
#include "ppdframe.h"
#include "ppdproperties.h"

#include "ppd/camera.hpp"
#include "ppd/odometry/ego_motion.hpp"
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/scene_cut.hpp"

#include <ppd/ppdmeta.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_odometry_debug);
#define GST_CAT_DEFAULT gst_ppd_odometry_debug

#define DEFAULT_HEIGHT 1.4
#define DEFAULT_PITCH 0.0
#define DEFAULT_HFOV 60.0
#define DEFAULT_RANSAC_THRESHOLD 1.5
#define DEFAULT_FAST_THRESHOLD 15
#define DEFAULT_RELATIVE_POSE PPD_ODOMETRY_RELATIVE_POSE_5POINT
#define DEFAULT_REJECTION PPD_ODOMETRY_REJECTION_PLANAR_3POINT
#define DEFAULT_MAX_GAP 2.0
#define DEFAULT_DETECT_CUTS TRUE
#define DEFAULT_SELF_CALIBRATE TRUE
/* Seconds of video between two ppd-camera messages, at most one each. */
#define CAMERA_MESSAGE_INTERVAL 2.0

/* How the relative pose is taken from the inliers (lib's OdometryParams::Refine). */
typedef enum {
  PPD_ODOMETRY_RELATIVE_POSE_5POINT,
  PPD_ODOMETRY_RELATIVE_POSE_8POINT,
  PPD_ODOMETRY_RELATIVE_POSE_PLANAR,
} PpdOdometryRelativePose;

/* How outliers are rejected (lib's OdometryParams::Rejection). */
typedef enum {
  PPD_ODOMETRY_REJECTION_PLANAR_3POINT,
  PPD_ODOMETRY_REJECTION_5POINT,
} PpdOdometryRejection;

static GType
ppd_odometry_relative_pose_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {PPD_ODOMETRY_RELATIVE_POSE_5POINT,
        "5-point essential matrix on the inliers (most accurate)", "5point"},
    {PPD_ODOMETRY_RELATIVE_POSE_8POINT,
        "Normalised 8-point on the inliers (the paper's step)", "8point"},
    {PPD_ODOMETRY_RELATIVE_POSE_PLANAR,
        "The planar 4-DoF model refined by least squares (fastest)", "planar"},
    {0, NULL, NULL}
  };
  return ppd_enum_type_once (&type, "PpdOdometryRelativePose", values);
}

static GType
ppd_odometry_rejection_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {PPD_ODOMETRY_REJECTION_PLANAR_3POINT,
        "The paper's planar 3-point RANSAC", "planar3"},
    {PPD_ODOMETRY_REJECTION_5POINT,
        "OpenCV's general 5-point RANSAC (the baseline)", "5point"},
    {0, NULL, NULL}
  };
  return ppd_enum_type_once (&type, "PpdOdometryRejection", values);
}

enum {
  PROP_0,
  PROP_CALIBRATION,
  PROP_GROUND_CALIBRATION,
  PROP_FX,
  PROP_FY,
  PROP_CX,
  PROP_CY,
  PROP_HFOV,
  PROP_CAMERA_HEIGHT,
  PROP_CAMERA_PITCH,
  PROP_RANSAC_THRESHOLD,
  PROP_FAST_THRESHOLD,
  PROP_RELATIVE_POSE,
  PROP_REJECTION,
  PROP_MAX_GAP,
  PROP_DETECT_CUTS,
  PROP_SELF_CALIBRATE,
};

/* What the element keeps between frames. */
struct OdometryState {
  std::unique_ptr<ppd::odo::EgoMotionEstimator> ego;
  bool measured_ground = false;  /* from ground-calibration: fixed */
  ppd::GroundPlane ground;
  PpdFrameScratch luma;     /* the luma of packed formats */
  PpdClock clock;
  guint64 frames = 0;
  guint64 bad_frames = 0;
  guint64 gaps = 0;
  ppd::odo::SceneCutDetector cuts;
  GstClockTime cut_last_rt = GST_CLOCK_TIME_NONE;  /* the frame before, running time */
  /* Self-calibration: what was not given, and the last estimate posted. */
  bool focal_given = true, height_given = true;
  bool self_calibrating = false;
  double video_time = 0, camera_posted_at = -INFINITY;
  ppd::odo::CameraEstimate camera_posted;
  bool camera_posted_once = false;
};

struct _GstPpdOdometry {
  GstVideoFilter parent;

  /* properties, under the object lock */
  gchar *calibration;
  gchar *ground_calibration;
  gdouble fx, fy, cx, cy, hfov, height, pitch_deg, ransac_threshold;
  gint fast_threshold;
  PpdOdometryRelativePose relative_pose;
  PpdOdometryRejection rejection;
  gdouble max_gap;
  gboolean detect_cuts;
  gboolean self_calibrate;
  gboolean height_set;  /* camera-height was set, not left at its default */
  gboolean pitch_set;   /* camera-pitch too */

  OdometryState *state;
};

G_DEFINE_TYPE (GstPpdOdometry, gst_ppd_odometry, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (ppdodometry, "ppdodometry", GST_RANK_NONE,
    GST_TYPE_PPD_ODOMETRY);

/* Formats whose first plane (or every other byte) is the luma. */
#define ODO_CAPS "video/x-raw, format = (string) { GRAY8, I420, YV12, NV12, NV21, " \
    "Y42B, Y444, YUY2, UYVY }, width = (int) [ 64, 4096 ], height = (int) [ 48, 4096 ], " \
    "framerate = (fraction) [ 0/1, MAX ]"

PPD_FILTER_PAD_TEMPLATES (ODO_CAPS);

#define ODO(member) PPD_MEMBER (GstPpdOdometry, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_CALIBRATION, "calibration", "Calibration",
      "Camera calibration: a KITTI calib.txt (its P0), or an OpenCV YAML/XML "
      "file with camera_matrix (and image_width, image_height); overrides "
      "fx, fy, cx, cy", ODO (calibration), NULL),
  ppd_property_string (PROP_GROUND_CALIBRATION, "ground-calibration", "Ground calibration",
      "The image-to-road homography measured with ppd-calibrate-ground (a "
      "YAML file; scaled to the video's size); replaces the one from the "
      "camera height and pitch in the meta", ODO (ground_calibration), NULL),
  ppd_property_number (PROP_FX, "fx", "fx", "Focal length in pixels (0: from hfov)",
      ODO (fx), 0, 100000, 0),
  ppd_property_number (PROP_FY, "fy", "fy", "Vertical focal length in pixels (0: from hfov)",
      ODO (fy), 0, 100000, 0),
  ppd_property_number (PROP_CX, "cx", "cx", "Principal point column (0: the centre)",
      ODO (cx), 0, 100000, 0),
  ppd_property_number (PROP_CY, "cy", "cy", "Principal point row (0: the centre)",
      ODO (cy), 0, 100000, 0),
  ppd_property_number (PROP_HFOV, "hfov", "Horizontal field of view",
      "Degrees, used when no focal length is given", ODO (hfov), 10, 170, DEFAULT_HFOV),
  ppd_property_number (PROP_CAMERA_HEIGHT, "camera-height", "Camera height",
      "Metres above the road; sets the scale of every distance (not set: "
      "learnt from the lane width when self-calibrate is on)", ODO (height), 0.2, 10,
      DEFAULT_HEIGHT).marking (ODO (height_set)),
  ppd_property_number (PROP_CAMERA_PITCH, "camera-pitch", "Camera pitch",
      "Degrees, positive looking down at the road", ODO (pitch_deg), -30, 30,
      DEFAULT_PITCH).marking (ODO (pitch_set)),
  ppd_property_number (PROP_RANSAC_THRESHOLD, "ransac-threshold", "RANSAC threshold",
      "Sampson distance of an inlier, pixels (planar and 5-point models)",
      ODO (ransac_threshold), 0.1, 20, DEFAULT_RANSAC_THRESHOLD),
  ppd_property_number (PROP_FAST_THRESHOLD, "fast-threshold", "FAST threshold",
      "Corner detector contrast threshold", ODO (fast_threshold), 1, 255,
      DEFAULT_FAST_THRESHOLD),
  ppd_property_enum (PROP_RELATIVE_POSE, "relative-pose", "Relative pose",
      "How the frame-to-frame rotation and direction are taken from the inliers",
      ODO (relative_pose), ppd_odometry_relative_pose_get_type, DEFAULT_RELATIVE_POSE),
  ppd_property_enum (PROP_REJECTION, "outlier-rejection", "Outlier rejection",
      "How matches that do not fit the car's motion are rejected", ODO (rejection),
      ppd_odometry_rejection_get_type, DEFAULT_REJECTION),
  ppd_property_number (PROP_MAX_GAP, "max-gap", "Maximum gap",
      "Seconds between two frames above which they are not compared (a gap "
      "in the video): the motion is measured again from the next frame on",
      ODO (max_gap), 0.01, 3600, DEFAULT_MAX_GAP).with_flags (PPD_PROPERTY_PLAYING),
  ppd_property_boolean (PROP_DETECT_CUTS, "detect-cuts", "Detect scene cuts",
      "Find the cuts of an edited video (the picture jumps to another shot) "
      "and treat each as a gap: measure again after it and send a ppd-gap "
      "(reason \"scene cut\") downstream", ODO (detect_cuts),
      DEFAULT_DETECT_CUTS).with_flags (PPD_PROPERTY_PLAYING),
  ppd_property_boolean (PROP_SELF_CALIBRATE, "self-calibrate", "Self-calibrate",
      "Learn from the video what is not given of the camera: the focal "
      "length when there is no calibration (from turns), the height when "
      "camera-height is not set (from the lane width), the pitch (from the "
      "lane lines); posts ppd-camera messages", ODO (self_calibrate),
      DEFAULT_SELF_CALIBRATE).with_flags (PPD_PROPERTY_READWRITE),
};

static gboolean
gst_ppd_odometry_set_info (GstVideoFilter * filter, GstCaps * incaps,
    GstVideoInfo * in_info, GstCaps * outcaps, GstVideoInfo * out_info)
{
  GstPpdOdometry *self = GST_PPD_ODOMETRY (filter);
  const int w = GST_VIDEO_INFO_WIDTH (in_info), h = GST_VIDEO_INFO_HEIGHT (in_info);

  GST_OBJECT_LOCK (self);
  const std::string calib = self->calibration ? self->calibration : "";
  const std::string ground_calib = self->ground_calibration ? self->ground_calibration : "";
  ppd::Intrinsics k;
  k.fx = self->fx;
  k.fy = self->fy;
  k.cx = self->cx;
  k.cy = self->cy;
  const double hfov = self->hfov;
  const bool self_calibrate = self->self_calibrate;
  bool height_given = self->height_set;
  const bool pitch_given = self->pitch_set;
  ppd::odo::OdometryParams p;
  p.mount.height = self->height;
  p.mount.pitch = self->pitch_deg * M_PI / 180.0;
  p.ransac_threshold_px = p.planar_threshold_px = self->ransac_threshold;
  p.features.fast_threshold = self->fast_threshold;
  p.refine = self->relative_pose == PPD_ODOMETRY_RELATIVE_POSE_8POINT ?
      ppd::odo::OdometryParams::Refine::EightPoint :
      self->relative_pose == PPD_ODOMETRY_RELATIVE_POSE_PLANAR ?
      ppd::odo::OdometryParams::Refine::Planar : ppd::odo::OdometryParams::Refine::FivePoint;
  p.rejection = self->rejection == PPD_ODOMETRY_REJECTION_5POINT ?
      ppd::odo::OdometryParams::Rejection::FivePoint :
      ppd::odo::OdometryParams::Rejection::Planar3Point;
  GST_OBJECT_UNLOCK (self);

  bool assumed = false;
  try {
    if (!calib.empty ()) {
      const ppd::odo::CameraCalibration c = ppd::odo::readCameraCalibration (calib);
      k = c.intrinsics;
      /* A file that has the mount (ppd-record --save-calibration writes it)
       * gives it, unless the properties say otherwise. */
      if (c.camera_height > 0 && !height_given) {
        p.mount.height = c.camera_height;
        height_given = true;
      }
      if (std::isfinite (c.camera_pitch) && !pitch_given)
        p.mount.pitch = c.camera_pitch;
      if (!std::isfinite (k.fx) || !std::isfinite (k.fy) || !std::isfinite (k.cx) ||
          !std::isfinite (k.cy) || k.cx < 0 || k.cy < 0)
        throw std::runtime_error (calib + ": focal length or principal point is "
            "not a finite positive number");
      /* A calibration made at another size applies scaled, if the frames
       * have its shape: another aspect ratio is another camera or a crop. */
      if (k.width > 0 && k.height > 0 && (k.width != w || k.height != h)) {
        const double aspect = double (k.width) / k.height, frames = double (w) / h;
        if (std::abs (aspect / frames - 1) > 0.01) {
          GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
              ("The calibration is for %dx%d images, the video is %dx%d: another "
                  "aspect ratio (another camera, or cropped video).", k.width, k.height, w, h),
              ("%s", calib.c_str ()));
          return FALSE;
        }
        k = k.scaledTo (w, h);
      }
    } else if (!(k.fx > 0 && k.fy > 0)) {
      k = ppd::Intrinsics::fromHorizontalFov (w, h, hfov);
      assumed = true;
    }
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Unusable calibration."),
        ("%s", e.what ()));
    return FALSE;
  }
  if (!(k.cx > 0))
    k.cx = 0.5 * w;
  if (!(k.cy > 0))
    k.cy = 0.5 * h;
  k.width = w;
  k.height = h;
  if (k.cx >= w || k.cy >= h) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The calibration does not fit %dx%d frames.", w, h),
        ("principal point (%.1f, %.1f)", k.cx, k.cy));
    return FALSE;
  }
  if (assumed && self_calibrate)
    GST_ELEMENT_WARNING (self, RESOURCE, SETTINGS,
        ("No camera calibration: starting from a %.0f degree field of view and "
            "%.2f m camera height, and learning the camera from the video "
            "(ppd-camera messages); speeds and distances are approximate until "
            "it has.", hfov, p.mount.height), (NULL));
  else if (assumed)
    GST_ELEMENT_WARNING (self, RESOURCE, SETTINGS,
        ("No camera calibration: assuming a %.0f degree field of view and "
            "%.2f m camera height; speeds and distances are approximate.", hfov,
            p.mount.height), (NULL));
  p.intrinsics = k;
  /* What was not given is learnt; a measured road keeps its height. */
  p.self_calibrate_focal = self_calibrate && assumed;
  p.self_calibrate_height = self_calibrate && !height_given && ground_calib.empty ();
  p.self_calibration.prior_hfov_deg = 2 * std::atan (0.5 * w / k.fx) * 180 / M_PI;
  p.self_calibration.prior_height = p.mount.height;

  ppd::GroundPlane measured;
  if (!ground_calib.empty ()) {
    try {
      const ppd::odo::GroundCalibration g = ppd::odo::readGroundCalibration (ground_calib);
      measured = ppd::GroundPlane (g.image_to_ground).scaled (g.size, cv::Size (w, h));
    } catch (const std::exception & e) {
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Unusable ground calibration."),
          ("%s", e.what ()));
      return FALSE;
    }
  }

  delete self->state;
  self->state = new OdometryState ();
  self->state->ego = std::make_unique<ppd::odo::EgoMotionEstimator>(p);
  self->state->measured_ground = !ground_calib.empty ();
  self->state->focal_given = !p.self_calibrate_focal;
  self->state->height_given = !p.self_calibrate_height;
  self->state->self_calibrating = p.self_calibrate_focal || p.self_calibrate_height;
  self->state->ground = self->state->measured_ground ? measured : ppd::GroundPlane (k, p.mount);
  ppd_clock_set_caps (self->state->clock, incaps);
  GST_INFO_OBJECT (self, "fx %.1f fy %.1f cx %.1f cy %.1f, camera %.2f m, pitch %.2f deg",
      k.fx, k.fy, k.cx, k.cy, p.mount.height, p.mount.pitch * 180 / M_PI);
  return TRUE;
}

/* Whether the picture jumped (a scene cut) since the frame before, `dt`
 * seconds ago: if so the ppd-gap goes downstream now, before this frame, and
 * as a message. A gap found otherwise (`other_gap`) starts the comparison
 * again instead. TRUE for either: the motion is measured again from here. */
static gboolean
gst_ppd_odometry_scene_cut (GstPpdOdometry * self, GstVideoFrame * frame, double dt,
    gboolean other_gap)
{
  GstBaseTransform *trans = GST_BASE_TRANSFORM (self);
  OdometryState *st = self->state;
  GST_OBJECT_LOCK (self);
  const gboolean enabled = self->detect_cuts;
  GST_OBJECT_UNLOCK (self);
  const GstClockTime pts = GST_BUFFER_PTS (frame->buffer);
  const GstClockTime rt = GST_CLOCK_TIME_IS_VALID (pts) && trans->segment.format == GST_FORMAT_TIME ?
      gst_segment_to_running_time (&trans->segment, GST_FORMAT_TIME, pts) : GST_CLOCK_TIME_NONE;
  const GstClockTime last_rt = st->cut_last_rt;
  st->cut_last_rt = rt;
  if (!enabled || other_gap)
    st->cuts.reset ();  /* when on again, or after the gap: nothing to compare with */
  if (!enabled)
    return other_gap;

  ppd::odo::SceneCut c;
  try {
    c = st->cuts.push (ppd_frame_luma (frame, st->luma), dt);
  } catch (const std::exception & e) {
    GST_WARNING_OBJECT (self, "scene cut detection: %s", e.what ());
    return other_gap;
  }
  GST_LOG_OBJECT (self, "scene change %.3f (intensity %.3f, gradient %.3f, %.3f s)", c.score,
      c.intensity, c.gradient, dt);
  if (!c.cut || other_gap)
    return other_gap;

  GST_INFO_OBJECT (self, "scene cut before %" GST_TIME_FORMAT ", %.3f s after the frame "
      "before (score %.1f, intensity distance %.3f, gradient %.3f)", GST_TIME_ARGS (pts), dt,
      c.score, c.intensity, c.gradient);
  /* Untimed frames: the cut is at this frame, with no time between. */
  const GstClockTime lost = GST_CLOCK_TIME_IS_VALID (last_rt) ? last_rt : rt;
  const GstClockTime resumed = GST_CLOCK_TIME_IS_VALID (rt) ? rt : lost;
  if (GST_CLOCK_TIME_IS_VALID (lost) && GST_CLOCK_TIME_IS_VALID (resumed)) {
    gst_pad_push_event (GST_BASE_TRANSFORM_SRC_PAD (trans),
        gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM,
            ppd_gap_structure_new (lost, resumed, PPD_GAP_REASON_SCENE_CUT)));
    gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self),
            ppd_gap_structure_new (lost, resumed, PPD_GAP_REASON_SCENE_CUT)));
  }
  return TRUE;
}

/* What the element knows of the camera, as the ppd-camera message's structure. */
static GstStructure *
camera_structure_new (const OdometryState * st, gboolean final)
{
  const ppd::odo::VisualOdometry & vo = st->ego->odometry ();
  const ppd::odo::CameraEstimate e = vo.cameraEstimate ();
  const ppd::Intrinsics & k = vo.intrinsics ();
  const ppd::CameraMount & m = vo.mount ();
  /* Given figures are reported as given, with no uncertainty. */
  const double fx = st->focal_given ? k.fx : e.intrinsics.fx;
  const double height = st->height_given ? m.height : e.mount.height;
  const char *focal_from = st->focal_given ? "given" : e.focal_measured ? "turns" : "prior";
  const char *height_from = st->height_given ? "given" : e.height_measured ? "lane-width" : "prior";
  const char *pitch_from = e.horizon_from_lanes ? "lane-lines" : e.pitch_measured ? "travel" : "prior";
  const double pitch = std::atan2 (k.cy - e.horizon_row, fx);
  return gst_structure_new ("ppd-camera",
      "final", G_TYPE_BOOLEAN, final,
      "width", G_TYPE_INT, k.width, "height", G_TYPE_INT, k.height,
      "fx", G_TYPE_DOUBLE, fx, "fy", G_TYPE_DOUBLE, fx * k.fy / k.fx,
      "cx", G_TYPE_DOUBLE, k.cx, "cy", G_TYPE_DOUBLE, k.cy,
      "focal-sigma", G_TYPE_DOUBLE, st->focal_given ? 0.0 : e.focal_sigma,
      "focal-from", G_TYPE_STRING, focal_from,
      "camera-height", G_TYPE_DOUBLE, height,
      "camera-height-sigma", G_TYPE_DOUBLE, st->height_given ? 0.0 : e.height_sigma,
      "camera-height-from", G_TYPE_STRING, height_from,
      "camera-pitch", G_TYPE_DOUBLE, pitch * 180 / M_PI,
      "camera-pitch-sigma", G_TYPE_DOUBLE, e.pitch_sigma * 180 / M_PI,
      "camera-pitch-from", G_TYPE_STRING, pitch_from,
      "horizon-row", G_TYPE_DOUBLE, e.horizon_row,
      "turned", G_TYPE_DOUBLE, e.turned * 180 / M_PI,
      "lane-views", G_TYPE_INT, e.lane_views,
      "working-fx", G_TYPE_DOUBLE, k.fx,
      "working-camera-height", G_TYPE_DOUBLE, m.height,
      "video-time", G_TYPE_DOUBLE, st->video_time, NULL);
}

/* Posts the camera estimate: at most every CAMERA_MESSAGE_INTERVAL seconds
 * of video when it moved (1 % in focal length or height, 0.1 degree in
 * pitch, or a figure now measured), and always when `final`. */
static void
gst_ppd_odometry_post_camera (GstPpdOdometry * self, gboolean final)
{
  OdometryState *st = self->state;
  if (!st || !st->ego)
    return;
  /* The interval first: the estimate is not asked for on every frame. */
  if (!final && st->video_time - st->camera_posted_at < CAMERA_MESSAGE_INTERVAL)
    return;
  const ppd::odo::CameraEstimate e = st->ego->odometry ().cameraEstimate ();
  const ppd::odo::CameraEstimate & last = st->camera_posted;
  if (!final) {
    const bool moved = !st->camera_posted_once ||
        std::abs (e.intrinsics.fx / last.intrinsics.fx - 1) > 0.01 ||
        std::abs (e.mount.height / last.mount.height - 1) > 0.01 ||
        std::abs (e.mount.pitch - last.mount.pitch) > 0.1 * M_PI / 180 ||
        e.focal_measured != last.focal_measured || e.height_measured != last.height_measured ||
        e.horizon_from_lanes != last.horizon_from_lanes;
    if (!moved)
      return;
  }
  st->camera_posted = e;
  st->camera_posted_once = true;
  st->camera_posted_at = st->video_time;
  GstStructure *s = camera_structure_new (st, final);
  GST_INFO_OBJECT (self, "camera: %" GST_PTR_FORMAT, s);
  gst_element_post_message (GST_ELEMENT (self), gst_message_new_element (GST_OBJECT (self), s));
}

static GstFlowReturn
gst_ppd_odometry_transform_frame_ip (GstVideoFilter * filter,
    GstVideoFrame * frame)
{
  GstPpdOdometry *self = GST_PPD_ODOMETRY (filter);
  OdometryState *st = self->state;
  GstBuffer *buf = frame->buffer;

  if (!st)
    return GST_FLOW_NOT_NEGOTIATED;

  /* Time since the last frame (ppdclock.h): a step back is taken as one
   * frame's time. */
  GST_OBJECT_LOCK (self);
  const double max_gap = self->max_gap;
  GST_OBJECT_UNLOCK (self);
  st->clock.clock.setMaxGap (max_gap);
  const ppd::FrameTime ft = ppd_clock_frame (st->clock, GST_ELEMENT (self),
      &GST_BASE_TRANSFORM (self)->segment, buf, "that step is taken as one frame's time");
  const double dt = ft.dt;
  /* A gap (or a flush): measure again after it instead of across it. */
  const bool gap = gst_ppd_odometry_scene_cut (self, frame, dt,
      st->frames > 0 && (ft.gap || ft.first));
  if (gap) {
    st->gaps++;
    GST_INFO_OBJECT (self, "gap of %.3f s before %" GST_TIME_FORMAT ": motion measured "
        "again from here", dt, GST_TIME_ARGS (GST_BUFFER_PTS (buf)));
    st->ego->gap ();
  }

  const cv::Mat gray = ppd_frame_luma (frame, st->luma);
  ppd::odo::EgoMotion e;
  try {
    e = st->ego->process (gray, dt);
  } catch (const std::exception & ex) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Odometry failed."), ("%s", ex.what ()));
    return GST_FLOW_ERROR;
  }
  const ppd::odo::OdometryStep & step = e.step;
  GST_LOG_OBJECT (self, "frame %" G_GUINT64_FORMAT ": step %.3f m%s, %d/%d inliers, road pitch "
      "%.2f deg, speed %.1f km/h, accel %.2f m/s2", st->frames, step.distance,
      step.stationary ? " (still)" : step.valid ? "" : " (not measured)", step.inliers,
      step.matches, e.road_pitch * 180 / M_PI, e.speed * 3.6, e.accel_long);

  /* The first frame has nothing to measure against: not a fault. */
  if (!step.valid && !step.stationary && st->frames > 0 && !gap) {
    st->bad_frames++;
    if (st->bad_frames == 1 || st->bad_frames % 300 == 0)
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("No motion could be measured in %" G_GUINT64_FORMAT " frame(s) "
              "(blank, frozen or featureless video?).", st->bad_frames),
          ("%d matches, %d inliers", step.matches, step.inliers));
  }
  st->frames++;

  PpdEgoMotionMeta *m = ppd_buffer_add_ego_motion_meta (buf);
  ppd_meta_set_ego_motion (m, e);
  /* The road as the camera sees it now: its learnt pitch (and, learning the
   * camera, its focal length and height), unless measured. */
  const ppd::odo::VisualOdometry & vo = st->ego->odometry ();
  if (!st->measured_ground)
    st->ground = ppd::GroundPlane (vo.intrinsics (), { vo.mount ().height, e.road_pitch });
  st->video_time += dt;
  if (st->self_calibrating)
    gst_ppd_odometry_post_camera (self, FALSE);
  const cv::Matx33d & H = st->ground.imageToGroundMatrix ();
  const gdouble h[9] = { H (0, 0), H (0, 1), H (0, 2), H (1, 0), H (1, 1), H (1, 2),
    H (2, 0), H (2, 1), H (2, 2) };
  ppd_ego_motion_meta_set_homography (m, h, GST_VIDEO_FRAME_WIDTH (frame),
      GST_VIDEO_FRAME_HEIGHT (frame));
  return GST_FLOW_OK;
}

static gboolean
gst_ppd_odometry_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstPpdOdometry *self = GST_PPD_ODOMETRY (trans);
  if (self->state)
    ppd_clock_sink_event (self->state->clock, event);
  /* The stream's last word on the camera, before the application sees EOS. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && self->state && self->state->self_calibrating &&
      self->state->frames > 0)
    gst_ppd_odometry_post_camera (self, TRUE);
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_odometry_parent_class)->sink_event (trans, event);
}

static gboolean
gst_ppd_odometry_stop (GstBaseTransform * trans)
{
  GstPpdOdometry *self = GST_PPD_ODOMETRY (trans);
  delete self->state;
  self->state = NULL;
  return TRUE;
}

static void
gst_ppd_odometry_class_init (GstPpdOdometryClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdOdometry::state >;

  ppd_element_class_describe (element_class, "ppd visual odometry", "Filter/Analyzer/Video",
      "Measures the camera car's motion and attaches PpdEgoMotionMeta",
      &sink_template, &src_template);

  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_odometry_stop);
  /* A refused format or size: say which and why before the upstream element
   * reports the failed negotiation. */
  ppd_caps_install_transform_query (trans_class);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_odometry_sink_event);
  filter_class->set_info = GST_DEBUG_FUNCPTR (gst_ppd_odometry_set_info);
  filter_class->transform_frame_ip =
      GST_DEBUG_FUNCPTR (gst_ppd_odometry_transform_frame_ip);

  gst_type_mark_as_plugin_api (ppd_odometry_relative_pose_get_type (), (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (ppd_odometry_rejection_get_type (), (GstPluginAPIFlags) 0);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_odometry_debug, "ppdodometry", 0,
      "ppd visual odometry");
}

static void
gst_ppd_odometry_init (GstPpdOdometry * self)
{
  ppd_properties_init (self);
}
