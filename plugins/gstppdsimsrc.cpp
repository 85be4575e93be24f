/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppdsimsrc
 * @title: ppdsimsrc
 *
 * Renders what a dashcam sees while a driving scenario plays (docs/scenarios.md):
 * a road with lane markings, sidewalks, buildings and trees, other vehicles
 * and pedestrians, each following its plan. Optionally writes the exact ground
 * truth beside the video: per frame the ego pose, speed and every object in
 * view, the drive's driving events (docs/events.md), and the camera poses in
 * KITTI format. The same scenario and seed give bit-identical frames.
 *
 * `scenario` is a file, a name from the scenario library (`overtake`,
 * `sudden-stop-pedestrian`, …), a comma-separated list of either (played one
 * after the other as chapters of one drive), or `drive`: scenarios drawn at
 * random from the library until `drive-duration` seconds.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 ppdsimsrc scenario=overtake ground-truth=gt.json ! videoconvert ! autovideosink
 * ]| plays the overtake scenario and writes its ground truth.
 * |[
 * gst-launch-1.0 ppdsimsrc scenario=drive drive-duration=600 seed=7 ! video/x-raw,width=1242,height=375,framerate=10/1 ! fakesink
 * ]| a 10-minute random drive at KITTI's size and rate.
 *
 * With `is-live`, frames come at their time on the clock, as from a camera;
 * and, as a camera does, when the renderer falls behind (a loaded machine,
 * a large frame) the frames whose time has passed are skipped rather than
 * delivered late (`drop-late`), so that the simulator's own lag never
 * counts as the pipeline's latency.
 */
#include "gstppdsimsrc.h"
#include "ppdelement.h"
#include "ppdframe.h"
#include "ppdproperties.h"

#include "ppd/sim/drive.hpp"
#include "ppd/sim/ground_truth.hpp"
#include "ppd/sim/renderer.hpp"

#include <gst/video/video.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <memory>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_sim_src_debug);
#define GST_CAT_DEFAULT gst_ppd_sim_src_debug

#define DEFAULT_SCENARIO "drive"
#define DEFAULT_SEED 1
#define DEFAULT_DRIVE_DURATION 120.0
#define DEFAULT_NOISE 1.0
#define DEFAULT_DROP_LATE TRUE

enum {
  PROP_0,
  PROP_SCENARIO,
  PROP_SEED,
  PROP_DRIVE_DURATION,
  PROP_GROUND_TRUTH,
  PROP_IS_LIVE,
  PROP_DROP_LATE,
  PROP_TEXTURE_FOLDER,
  PROP_NOISE,
  PROP_EXPOSURE_WOBBLE,
  PROP_MOTION_BLUR,
};

struct SimState {
  std::unique_ptr<ppd::sim::Drive> drive;
  std::unique_ptr<ppd::sim::Renderer> renderer;
  std::unique_ptr<ppd::sim::GroundTruthWriter> truth;
  cv::Mat bgr;
  std::vector<ppd::sim::ObjectView> views;
};

struct _GstPpdSimSrc {
  GstPushSrc parent;

  /* properties, under the object lock */
  gchar *scenario;
  guint64 seed;
  gdouble drive_duration;
  gchar *ground_truth;
  gboolean is_live;
  gboolean drop_late;
  gchar *texture_folder;
  gdouble noise;
  gdouble exposure_wobble;
  gboolean motion_blur;

  /* streaming */
  SimState *state;
  GstVideoInfo info;
  long long frame;
  guint64 skipped;               /* frames a live camera did not capture */
};

G_DEFINE_TYPE (GstPpdSimSrc, gst_ppd_sim_src, GST_TYPE_PUSH_SRC);
GST_ELEMENT_REGISTER_DEFINE (ppdsimsrc, "ppdsimsrc", GST_RANK_NONE,
    GST_TYPE_PPD_SIM_SRC);

#define SIM_FORMATS "{ BGR, RGB, BGRx, RGBx, BGRA, RGBA, I420, NV12, GRAY8 }"

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("video/x-raw, format = (string) " SIM_FORMATS ", "
        "width = (int) [ 16, 8192 ], height = (int) [ 16, 8192 ], "
        "framerate = (fraction) [ 1/1, 240/1 ], "
        "pixel-aspect-ratio = (fraction) 1/1"));

/* Where scenario names are looked up: $PPD_SCENARIO_PATH, the source tree of
 * an uninstalled build, the installed library. */
static std::vector<std::string>
scenario_dirs ()
{
  std::vector<std::string> dirs;
  if (const char *env = g_getenv ("PPD_SCENARIO_PATH")) {
    gchar **parts = g_strsplit (env, G_SEARCHPATH_SEPARATOR_S, -1);
    for (gchar **p = parts; *p; p++)
      if (**p)
        dirs.push_back (*p);
    g_strfreev (parts);
  }
  dirs.push_back (PPD_SCENARIO_SOURCE_DIR);
  dirs.push_back (PPD_SCENARIO_INSTALL_DIR);
  return dirs;
}

#define SIMSRC(member) PPD_MEMBER (GstPpdSimSrc, member)
static const PpdProperty properties[] = {
  ppd_property_string (PROP_SCENARIO, "scenario", "Scenario",
      "Scenario file or library name, a comma-separated list of them "
      "(chapters of one drive), or \"drive\" for a random drive from the "
      "library", SIMSRC (scenario), DEFAULT_SCENARIO),
  ppd_property_number (PROP_SEED, "seed", "Seed",
      "Samples every range of the scenarios; the same seed gives the same "
      "frames", SIMSRC (seed), 0, G_MAXUINT64, DEFAULT_SEED),
  ppd_property_number (PROP_DRIVE_DURATION, "drive-duration", "Drive duration",
      "Length of a random drive (scenario=drive), seconds",
      SIMSRC (drive_duration), 1.0, 1e6, DEFAULT_DRIVE_DURATION),
  ppd_property_string (PROP_GROUND_TRUTH, "ground-truth", "Ground truth",
      "JSON file to write the ground truth to (and the KITTI poses beside "
      "it, as NAME.poses.txt); none when unset", SIMSRC (ground_truth), NULL),
  ppd_property_boolean (PROP_IS_LIVE, "is-live", "Is live",
      "Act as a live camera: frames come at their time on the clock", SIMSRC (is_live), FALSE),
  ppd_property_boolean (PROP_DROP_LATE, "drop-late", "Drop late",
      "Live: skip the frames whose capture time passed while the last one "
      "was rendered, as a camera does (their ground truth says "
      "captured: false); FALSE renders every frame, late", SIMSRC (drop_late), DEFAULT_DROP_LATE),
  ppd_property_string (PROP_TEXTURE_FOLDER, "texture-folder", "Texture folder",
      "Folder of images (PNG, JPEG, searched recursively), or a text file "
      "listing them one per line, used as the rears of vehicles; procedural "
      "rears when unset", SIMSRC (texture_folder), NULL),
  ppd_property_number (PROP_NOISE, "noise", "Noise",
      "Sensor noise, standard deviation in grey levels", SIMSRC (noise), 0.0, 64.0, DEFAULT_NOISE),
  ppd_property_number (PROP_EXPOSURE_WOBBLE, "exposure-wobble", "Exposure wobble",
      "Slow automatic-exposure swings, relative gain amplitude "
      "(0.05: +/- 5 %)", SIMSRC (exposure_wobble), 0.0, 0.5, 0.0),
  ppd_property_boolean (PROP_MOTION_BLUR, "motion-blur", "Motion blur",
      "Blend each frame with the last in proportion to the speed", SIMSRC (motion_blur), FALSE),
};

static void
gst_ppd_sim_src_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  ppd_properties_set_property (object, prop_id, value, pspec);
  /* Outside the object lock: gst_base_src_set_live() takes it itself. */
  if (prop_id == PROP_IS_LIVE)
    gst_base_src_set_live (GST_BASE_SRC (object), g_value_get_boolean (value));
}

/* Loads the drive the properties describe; posts an element error on failure. */
static std::unique_ptr<ppd::sim::Drive>
load_drive (GstPpdSimSrc * self, const std::string & spec, guint64 seed,
    double duration)
{
  const std::vector<std::string> dirs = scenario_dirs ();
  try {
    if (spec == "drive") {
      std::vector<std::string> files = ppd::sim::libraryScenarios (dirs);
      if (files.empty ()) {
        GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
            ("No scenario library found."),
            ("looked in $PPD_SCENARIO_PATH, %s and %s", PPD_SCENARIO_SOURCE_DIR,
                PPD_SCENARIO_INSTALL_DIR));
        return nullptr;
      }
      return std::make_unique<ppd::sim::Drive>(ppd::sim::Drive::random (files,
              seed, duration));
    }
    std::vector<std::string> files;
    /* Freed however the loop ends. */
    std::unique_ptr<gchar *, decltype (&g_strfreev)> names (g_strsplit (spec.c_str (),
            ",", -1), g_strfreev);
    for (gchar **n = names.get (); *n; n++) {
      gchar *name = g_strstrip (*n);
      if (!*name)
        continue;
      const std::string path = ppd::sim::findScenario (name, dirs);
      if (path.empty ()) {
        GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND,
            ("Scenario \"%s\" not found.", name),
            ("neither a file nor a name in the scenario library"));
        return nullptr;
      }
      files.push_back (path);
    }
    if (files.empty ()) {
      GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND, ("No scenario given."),
          (NULL));
      return nullptr;
    }
    return std::make_unique<ppd::sim::Drive>(ppd::sim::Drive::sequence (files,
            seed));
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("Cannot use scenario \"%s\".", spec.c_str ()), ("%s", e.what ()));
    return nullptr;
  }
}

static gboolean
gst_ppd_sim_src_start (GstBaseSrc * src)
{
  GstPpdSimSrc *self = GST_PPD_SIM_SRC (src);

  GST_OBJECT_LOCK (self);
  const std::string spec = self->scenario ? self->scenario : DEFAULT_SCENARIO;
  const guint64 seed = self->seed;
  const double duration = self->drive_duration;
  GST_OBJECT_UNLOCK (self);

  auto drive = load_drive (self, spec, seed, duration);
  if (!drive)
    return FALSE;
  self->state = new SimState ();
  self->state->drive = std::move (drive);
  self->frame = 0;
  self->skipped = 0;
  GST_INFO_OBJECT (self, "drive of %zu chapters, %.1f s",
      self->state->drive->chapters ().size (), self->state->drive->duration ());
  return TRUE;
}

static void
finish_truth (GstPpdSimSrc * self)
{
  SimState *st = self->state;
  if (!st || !st->truth)
    return;
  st->truth->finish (st->drive->events ());
  if (!st->truth->ok ())
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
        ("Could not write all of the ground truth."), (NULL));
  st->truth.reset ();
}

static gboolean
gst_ppd_sim_src_stop (GstBaseSrc * src)
{
  GstPpdSimSrc *self = GST_PPD_SIM_SRC (src);

  if (self->skipped)
    GST_INFO_OBJECT (self, "%" G_GUINT64_FORMAT " of %lld frames skipped: the renderer was "
        "behind the clock", self->skipped, self->frame);
  finish_truth (self);
  delete self->state;
  self->state = NULL;
  return TRUE;
}

static GstCaps *
gst_ppd_sim_src_fixate (GstBaseSrc * src, GstCaps * caps)
{
  GstPpdSimSrc *self = GST_PPD_SIM_SRC (src);
  ppd::sim::CameraSpec cam;
  if (self->state)
    cam = self->state->drive->camera ();

  caps = gst_caps_make_writable (caps);
  caps = gst_caps_truncate (caps);
  GstStructure *s = gst_caps_get_structure (caps, 0);
  gst_structure_fixate_field_nearest_int (s, "width", cam.width);
  gst_structure_fixate_field_nearest_int (s, "height", cam.height);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", cam.fps_num,
      cam.fps_den);
  gst_structure_fixate_field_string (s, "format", "I420");
  return GST_BASE_SRC_CLASS (gst_ppd_sim_src_parent_class)->fixate (src, caps);
}

static gboolean
gst_ppd_sim_src_set_caps (GstBaseSrc * src, GstCaps * caps)
{
  GstPpdSimSrc *self = GST_PPD_SIM_SRC (src);
  GstVideoInfo info;

  if (!gst_video_info_from_caps (&info, caps) || GST_VIDEO_INFO_FPS_N (&info) <= 0) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, ("Unusable caps."),
        ("%" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  SimState *st = self->state;
  if (!st)
    return FALSE;
  if (self->frame > 0 && (GST_VIDEO_INFO_FPS_N (&info) != GST_VIDEO_INFO_FPS_N (&self->info) ||
          GST_VIDEO_INFO_FPS_D (&info) != GST_VIDEO_INFO_FPS_D (&self->info))) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
        ("The frame rate cannot change during a drive."), (NULL));
    return FALSE;
  }
  self->info = info;
  /* Buffers from the base class's pool are one frame each. */
  gst_base_src_set_blocksize (src, GST_VIDEO_INFO_SIZE (&info));

  GST_OBJECT_LOCK (self);
  ppd::sim::RenderOptions opts;
  opts.noise_sigma = self->noise;
  opts.exposure_wobble = self->exposure_wobble;
  opts.motion_blur = self->motion_blur;
  if (self->texture_folder)
    opts.texture_folder = self->texture_folder;
  const std::string truth = self->ground_truth ? self->ground_truth : "";
  const guint64 seed = self->seed;
  GST_OBJECT_UNLOCK (self);

  try {
    if (self->frame == 0)
      st->drive->setFps (double (GST_VIDEO_INFO_FPS_N (&info)) /
          GST_VIDEO_INFO_FPS_D (&info));
    st->renderer = std::make_unique<ppd::sim::Renderer>(st->drive->camera (),
        GST_VIDEO_INFO_WIDTH (&info), GST_VIDEO_INFO_HEIGHT (&info), seed, opts);
    if (!opts.texture_folder.empty () && st->renderer->textureCount () == 0)
      GST_ELEMENT_WARNING (self, RESOURCE, NOT_FOUND,
          ("No images in texture folder \"%s\"; vehicles stay procedural.",
              opts.texture_folder.c_str ()), (NULL));
    if (!truth.empty () && !st->truth && self->frame == 0)
      st->truth = std::make_unique<ppd::sim::GroundTruthWriter>(truth,
          *st->drive, st->renderer->intrinsics (), st->renderer->mount ());
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE, ("%s", e.what ()), (NULL));
    return FALSE;
  }
  GST_INFO_OBJECT (self, "rendering %dx%d at %d/%d", GST_VIDEO_INFO_WIDTH (&info),
      GST_VIDEO_INFO_HEIGHT (&info), GST_VIDEO_INFO_FPS_N (&info),
      GST_VIDEO_INFO_FPS_D (&info));
  return TRUE;
}

static void
gst_ppd_sim_src_get_times (GstBaseSrc * src, GstBuffer * buffer,
    GstClockTime * start, GstClockTime * end)
{
  /* Live: the base class waits on the clock until each frame's time. */
  if (gst_base_src_is_live (src)) {
    GstClockTime ts = GST_BUFFER_PTS (buffer);
    if (GST_CLOCK_TIME_IS_VALID (ts)) {
      *start = ts;
      if (GST_BUFFER_DURATION_IS_VALID (buffer))
        *end = ts + GST_BUFFER_DURATION (buffer);
    }
  }
}

/* The one-plane formats: the frame's pixel type and the conversion from
 * the rendered BGR (-1: none, a copy). */
struct PackedFormat {
  GstVideoFormat format;
  int type, conversion;
};

static const PackedFormat packed_formats[] = {
  {GST_VIDEO_FORMAT_BGR, CV_8UC3, -1},
  {GST_VIDEO_FORMAT_RGB, CV_8UC3, cv::COLOR_BGR2RGB},
  {GST_VIDEO_FORMAT_BGRx, CV_8UC4, cv::COLOR_BGR2BGRA},
  {GST_VIDEO_FORMAT_BGRA, CV_8UC4, cv::COLOR_BGR2BGRA},
  {GST_VIDEO_FORMAT_RGBx, CV_8UC4, cv::COLOR_BGR2RGBA},
  {GST_VIDEO_FORMAT_RGBA, CV_8UC4, cv::COLOR_BGR2RGBA},
  {GST_VIDEO_FORMAT_GRAY8, CV_8UC1, cv::COLOR_BGR2GRAY},
};

static const PackedFormat *
packed_format (GstVideoFormat format)
{
  for (const PackedFormat & p : packed_formats)
    if (p.format == format)
      return &p;
  return NULL;
}

/* The rendered BGR frame into the negotiated format. */
static void
convert_frame (const cv::Mat & bgr, GstVideoFrame * frame)
{
  const GstVideoInfo *info = &frame->info;
  const int w = GST_VIDEO_INFO_WIDTH (info), h = GST_VIDEO_INFO_HEIGHT (info);
  auto plane = [&](int p, int type, int rows, int cols) {
    return ppd_frame_plane (frame, p, type, rows, cols);
  };
  switch (GST_VIDEO_INFO_FORMAT (info)) {
    case GST_VIDEO_FORMAT_BGR:
    case GST_VIDEO_FORMAT_RGB:
    case GST_VIDEO_FORMAT_BGRx:
    case GST_VIDEO_FORMAT_BGRA:
    case GST_VIDEO_FORMAT_RGBx:
    case GST_VIDEO_FORMAT_RGBA:
    case GST_VIDEO_FORMAT_GRAY8:{
      const PackedFormat *packed = packed_format (GST_VIDEO_INFO_FORMAT (info));
      cv::Mat out = plane (0, packed->type, h, w);
      if (packed->conversion < 0)
        bgr.copyTo (out);
      else
        cv::cvtColor (bgr, out, packed->conversion);
      break;
    }
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_NV12:{
      /* OpenCV writes I420 as one contiguous block (for even sizes); copy
       * it plane by plane into the frame's strides. */
      const int ew = w & ~1, eh = h & ~1;
      cv::Mat even = bgr (cv::Rect (0, 0, ew, eh)), yuv;
      cv::cvtColor (even, yuv, cv::COLOR_BGR2YUV_I420);
      cv::Mat y = plane (0, CV_8UC1, h, w);
      yuv.rowRange (0, eh).copyTo (y (cv::Rect (0, 0, ew, eh)));
      if (ew < w)
        y.col (w - 1).setTo (128);
      if (eh < h)
        y.row (h - 1).setTo (128);
      const int cw = ew / 2, ch = eh / 2;
      const uint8_t *u = yuv.ptr (eh), *v = u + cw * ch;
      if (GST_VIDEO_INFO_FORMAT (info) == GST_VIDEO_FORMAT_I420) {
        for (int p = 1; p <= 2; p++) {
          cv::Mat dst = plane (p, CV_8UC1, GST_VIDEO_FRAME_COMP_HEIGHT (frame, p),
              GST_VIDEO_FRAME_COMP_WIDTH (frame, p));
          dst.setTo (128);
          cv::Mat src (ch, cw, CV_8UC1, (void *) (p == 1 ? u : v));
          src.copyTo (dst (cv::Rect (0, 0, cw, ch)));
        }
      } else {
        cv::Mat uv = plane (1, CV_8UC2, GST_VIDEO_FRAME_COMP_HEIGHT (frame, 1),
            GST_VIDEO_FRAME_COMP_WIDTH (frame, 1));
        uv.setTo (cv::Scalar (128, 128));
        cv::Mat us (ch, cw, CV_8UC1, (void *) u), vs (ch, cw, CV_8UC1, (void *) v);
        cv::Mat planes[2] = { us, vs }, merged;
        cv::merge (planes, 2, merged);
        merged.copyTo (uv (cv::Rect (0, 0, cw, ch)));
      }
      break;
    }
    default:
      g_assert_not_reached ();
  }
}

/* Live, behind the clock: on to the frame being captured now. The frames
 * in between are not rendered; their ground truth has the ego only. */
static void
skip_late_frames (GstPpdSimSrc * self)
{
  SimState *st = self->state;
  GST_OBJECT_LOCK (self);
  const gboolean drop = self->drop_late;
  GST_OBJECT_UNLOCK (self);
  if (!drop || !gst_base_src_is_live (GST_BASE_SRC (self)))
    return;
  GstClock *clock = gst_element_get_clock (GST_ELEMENT (self));
  if (!clock)
    return;
  const GstClockTime now = gst_clock_get_time (clock);
  gst_object_unref (clock);
  const GstClockTime base = gst_element_get_base_time (GST_ELEMENT (self));
  if (now <= base)
    return;
  const gint fn = GST_VIDEO_INFO_FPS_N (&self->info), fd = GST_VIDEO_INFO_FPS_D (&self->info);
  /* The newest frame whose capture time has come. */
  const long long due = MIN ((long long) gst_util_uint64_scale (now - base, fn, fd * GST_SECOND),
      st->drive->frameCount ());
  if (due <= self->frame)
    return;
  GST_LOG_OBJECT (self, "%lld frames late: skipping them", due - self->frame);
  for (; self->frame < due; self->frame++) {
    if (st->truth)
      st->truth->addUncapturedFrame (st->drive->frame (self->frame));
    self->skipped++;
  }
}

static GstFlowReturn
gst_ppd_sim_src_fill (GstPushSrc * psrc, GstBuffer * buffer)
{
  GstPpdSimSrc *self = GST_PPD_SIM_SRC (psrc);
  SimState *st = self->state;

  if (!st || !st->renderer) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, ("Not negotiated."), (NULL));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  skip_late_frames (self);
  if (self->frame >= st->drive->frameCount ()) {
    GST_DEBUG_OBJECT (self, "end of the drive");
    finish_truth (self);
    return GST_FLOW_EOS;
  }

  try {
    const ppd::sim::FrameState & f = st->drive->frame (self->frame);
    st->renderer->render (f, st->drive->road (), st->bgr,
        st->truth ? &st->views : nullptr);
    if (st->truth)
      st->truth->addFrame (f, st->views);
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Simulation failed."), ("%s",
            e.what ()));
    return GST_FLOW_ERROR;
  }

  GstVideoFrame vframe;
  if (!gst_video_frame_map (&vframe, &self->info, buffer, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR (self, RESOURCE, WRITE, ("Could not map the buffer."),
        (NULL));
    return GST_FLOW_ERROR;
  }
  convert_frame (st->bgr, &vframe);
  gst_video_frame_unmap (&vframe);

  const gint fn = GST_VIDEO_INFO_FPS_N (&self->info), fd = GST_VIDEO_INFO_FPS_D (&self->info);
  const GstClockTime pts = gst_util_uint64_scale (self->frame, fd * GST_SECOND, fn);
  const GstClockTime next = gst_util_uint64_scale (self->frame + 1, fd * GST_SECOND, fn);
  GST_BUFFER_PTS (buffer) = pts;
  GST_BUFFER_DTS (buffer) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (buffer) = next - pts;
  GST_BUFFER_OFFSET (buffer) = self->frame;
  GST_BUFFER_OFFSET_END (buffer) = self->frame + 1;
  self->frame++;
  return GST_FLOW_OK;
}

static gboolean
gst_ppd_sim_src_is_seekable (GstBaseSrc * src)
{
  return FALSE;
}

static void
gst_ppd_sim_src_class_init (GstPpdSimSrcClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSrcClass *base_class = GST_BASE_SRC_CLASS (klass);
  GstPushSrcClass *push_class = GST_PUSH_SRC_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->set_property = gst_ppd_sim_src_set_property;
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdSimSrc::state >;

  ppd_element_class_describe (element_class, "ppd driving simulator", "Source/Video",
      "Renders first-person driving scenarios with exact ground truth",
      NULL, &src_template);

  base_class->start = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_start);
  base_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_stop);
  base_class->fixate = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_fixate);
  base_class->set_caps = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_set_caps);
  base_class->get_times = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_get_times);
  base_class->is_seekable = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_is_seekable);
  push_class->fill = GST_DEBUG_FUNCPTR (gst_ppd_sim_src_fill);

  GST_DEBUG_CATEGORY_INIT (gst_ppd_sim_src_debug, "ppdsimsrc", 0,
      "ppd driving simulator");
}

static void
gst_ppd_sim_src_init (GstPpdSimSrc * self)
{
  ppd_properties_init (self);
  gst_video_info_init (&self->info);
  gst_base_src_set_format (GST_BASE_SRC (self), GST_FORMAT_TIME);
  gst_base_src_set_live (GST_BASE_SRC (self), FALSE);
}
