/* SPDX-License-Identifier: LGPL-2.1-or-later */
/**
 * SECTION:element-ppddetect
 * @title: ppddetect
 *
 * Pedestrians and vehicles in each frame (Ryoo et al., section 5), with their
 * place on the road: attaches a #PpdObjectsMeta (and a
 * GstVideoRegionOfInterestMeta per detection) to every frame it searched,
 * even when it found nothing.
 *
 * `detector` picks the backend: OpenCV's HOG people detectors (Dalal-Triggs,
 * Daimler; built in, nothing to download) with the vehicle-rear model
 * ppd-train-detector trained (`vehicle-model`; one comes with ppd), or
 * `dnn`, a small COCO detector
 * given by `model` (Yolo-Fastest darknet `.weights` with its `.cfg` beside it,
 * or a Yolo-FastestV2, YOLOX or NanoDet `.onnx`), recognised from the file.
 *
 * The road comes from the #PpdEgoMotionMeta that ppdodometry attaches
 * upstream: with it each detection gets its metric ground position (the
 * bottom centre of its box through the homography) and, with `geometry`, only
 * boxes of a size that a road user standing on the road at that row can have
 * are searched (HOG) and kept (all backends). Without it there are no ground
 * positions, and a warning says so once.
 *
 * With the road known, the DNN backend looks twice: at the whole frame and,
 * magnified `zoom` times, at the region around the horizon, where far road
 * users are only a few pixels tall in the network's input. `model-input-size`
 * runs the network at another square than its own (320 or 416, say: the cost
 * against the accuracy is in docs/detection.md). The HOG backends
 * find objects down to their window's size (`min-height` upsamples for
 * smaller ones).
 *
 * `inpainting-verification` (by default with the HOG detectors, not the
 * DNN) checks every pedestrian candidate as the paper does (Figure 5,
 * equation 4): its box is inpainted from the surroundings,
 * and a box that comes back much like itself was background (a pole, a
 * facade edge) and is dropped; `inpainting-threshold` says how unlike it
 * must be.
 *
 * `interval` runs the detector every N frames; ppdtrack fills the gaps.
 * `interval=0` (auto) detects as often as the CPU allows, on a thread of
 * its own: a frame that comes while the detector is idle is detected, the
 * others pass without a #PpdObjectsMeta, and at least every `max-interval`
 * frames one is detected (the stream waits for the detector if it must).
 * Frames leave in order, each detected one with its own detections, so
 * the element delays the stream by about one detection (reported in the
 * latency query). Once a second of stream it posts a `ppd-detect-rate`
 * element message: `frames`, `detections` (guint), `mean-interval` (frames
 * per detection) and `detect-ms` (mean wall time of a detection, gdouble).
 *
 * `threads` sets how many threads OpenCV's parallel loops use: one setting
 * for the process (every OpenCV call in it, ppdodometry's too), restored
 * when the element stops; by default OpenCV's own, every core. `threads=0` with
 * `interval=0` leaves the streaming thread, which works beside the
 * detector, a core of its own: faster for a detector that keeps up within
 * `max-interval` on the others (YOLOX at 320x320 on two cores: 0.93 of the
 * wall time), slower for one the stream must wait for (at 416: 1.15).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=drive.mp4 ! decodebin ! videoconvert ! video/x-raw,format=I420 !
 *     ppdodometry ! ppddetect detector=dnn model=yolox_nano.onnx ! ppdmetadump location=objects.jsonl ! fakesink
 * ]|
 */
#include "gstppddetect.h"
#include "ppdbundled.h"
#include "ppdcaps.h"
#include "ppdelement.h"
#include "ppdframe.h"
#include "ppdlibmeta.h"
#include "ppdproperties.h"

#include "ppd/detect/detection_worker.hpp"
#include "ppd/detect/road_user_detector.hpp"

#include <ppd/ppdmeta.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <deque>
#include <memory>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC (gst_ppd_detect_debug);
#define GST_CAT_DEFAULT gst_ppd_detect_debug

typedef enum {
  PPD_DETECT_BACKEND_HOG_DALAL_TRIGGS,
  PPD_DETECT_BACKEND_HOG_DAIMLER,
  PPD_DETECT_BACKEND_DNN,
} PpdDetectBackend;

#define DEFAULT_BACKEND PPD_DETECT_BACKEND_HOG_DALAL_TRIGGS
#define DEFAULT_CONFIDENCE 0.3
#define DEFAULT_NMS 0.45
#define DEFAULT_INTERVAL 1
/* At least every second frame: at three, YOLOX's vehicle MOTA on rendered
 * drives read from H.264 files fell 0.057 below detection on every frame;
 * at two, 0.012 (docs/pipelines.md, "max-interval=2 for YOLOX too"). */
#define DEFAULT_MAX_INTERVAL 2
#define DEFAULT_THREADS -1
#define DEFAULT_GEOMETRY TRUE
#define DEFAULT_ZOOM 2.5
#define DEFAULT_MODEL_INPUT_SIZE 0
#define DEFAULT_MIN_HEIGHT 0
#define DEFAULT_SCALE_STEP 1.15
#define DEFAULT_INPAINTING_VERIFICATION TRUE
#define DEFAULT_INPAINTING_THRESHOLD 0.35

enum {
  PROP_0,
  PROP_DETECTOR,
  PROP_MODEL,
  PROP_CONFIG,
  PROP_CONFIDENCE,
  PROP_NMS,
  PROP_INTERVAL,
  PROP_MAX_INTERVAL,
  PROP_THREADS,
  PROP_GEOMETRY,
  PROP_VEHICLE_MODEL,
  PROP_ZOOM,
  PROP_MODEL_INPUT_SIZE,
  PROP_MIN_HEIGHT,
  PROP_SCALE_STEP,
  PROP_INPAINTING_VERIFICATION,
  PROP_INPAINTING_THRESHOLD,
};

static GType
ppd_detect_backend_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {PPD_DETECT_BACKEND_HOG_DALAL_TRIGGS,
        "OpenCV's Dalal-Triggs HOG people detector (64x128)", "hog-dalal-triggs"},
    {PPD_DETECT_BACKEND_HOG_DAIMLER,
        "OpenCV's Daimler HOG people detector (48x96, smaller people)", "hog-daimler"},
    {PPD_DETECT_BACKEND_DNN,
        "A COCO detector run by OpenCV's dnn module (model=)", "dnn"},
    {0, NULL, NULL}
  };
  return ppd_enum_type_once (&type, "PpdDetectBackend", values);
}

/* OpenCV's thread count is the process's: one element changes it at a time. */
static GMutex opencv_threads_lock;

/* A frame waiting to leave (interval=0): its detection's ticket, if it is
 * being detected. */
struct HeldFrame {
  GstBuffer *buffer;
  std::shared_ptr<const ppd::det::DetectionWorker::Ticket> ticket;
};

/* What the element keeps while running. */
struct DetectState {
  std::unique_ptr<ppd::det::RoadUserDetector> detector;
  GQuark detector_name = 0;
  guint interval = 1;  /* 0: auto, on the worker */
  guint max_interval = DEFAULT_MAX_INTERVAL;
  guint64 frames = 0;
  bool warned_no_road = false;
  /* OpenCV's thread count before `threads` changed it, and what it set (-1: unchanged) */
  int opencv_threads_before = -1, opencv_threads_set = -1;
  PpdFrameScratch scratch;  /* conversions, reused (by the worker, if any) */
  std::vector<ppd::det::Detection> found;

  /* interval=0 */
  std::unique_ptr<ppd::det::DetectionWorker> worker;
  std::deque<HeldFrame> held;  /* in arrival order */
  guint since_detection = 0;   /* frames since the last one handed to the worker */
  /* the rate report: since report_start (stream time of a frame) */
  GstClockTime report_start = GST_CLOCK_TIME_NONE;
  guint report_frames = 0, report_detections = 0;
  double report_ms = 0;

  ~DetectState () {
    worker.reset ();  /* waits for the frame it may be reading */
    for (HeldFrame & f : held)
      gst_buffer_unref (f.buffer);
  }
};

struct _GstPpdDetect {
  GstVideoFilter parent;

  /* properties, under the object lock */
  PpdDetectBackend backend;
  gchar *model;
  gchar *config;
  gdouble confidence, nms, zoom, scale_step;
  guint min_height;
  guint model_input_size;
  guint interval, max_interval;
  gint threads;
  gboolean geometry;
  gchar *vehicle_model;
  gboolean inpainting_verification;
  gboolean inpainting_verification_set;  /* else: on for HOG, off for DNN */
  gdouble inpainting_threshold;

  DetectState *state;
};

G_DEFINE_TYPE (GstPpdDetect, gst_ppd_detect, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (ppddetect, "ppddetect", GST_RANK_NONE, GST_TYPE_PPD_DETECT);

/* At most 4096x4096, as ppdodometry: the HOG scan of a larger frame takes
 * seconds (an 8000x8000 one minutes). */
#define DETECT_CAPS "video/x-raw, format = (string) { I420, NV12, GRAY8, BGR, RGB, " \
    "BGRx, BGRA, RGBx, RGBA }, width = (int) [ 64, 4096 ], height = (int) [ 48, 4096 ], " \
    "framerate = (fraction) [ 0/1, MAX ]"

PPD_FILTER_PAD_TEMPLATES (DETECT_CAPS);

/* Unless set, verification is on for the HOG detectors and off for the
 * DNN: it removes most of HOG's false pedestrians, while YOLOX has few and
 * would lose true ones (docs/detection.md). Under the object lock. */
static gboolean
inpainting_verification (GstPpdDetect * self)
{
  if (self->inpainting_verification_set)
    return self->inpainting_verification;
  return self->backend != PPD_DETECT_BACKEND_DNN;
}

static void
read_inpainting_verification (GObject * object, GValue * value)
{
  GST_OBJECT_LOCK (object);
  g_value_set_boolean (value, inpainting_verification (GST_PPD_DETECT (object)));
  GST_OBJECT_UNLOCK (object);
}

#define DETECT(member) PPD_MEMBER (GstPpdDetect, member)
static const PpdProperty properties[] = {
  ppd_property_enum (PROP_DETECTOR, "detector", "Detector",
      "The detection backend", DETECT (backend), ppd_detect_backend_get_type, DEFAULT_BACKEND),
  ppd_property_string (PROP_MODEL, "model", "Model",
      "For detector=dnn: a darknet .weights (its .cfg beside it, or config=) "
      "or an ONNX file of Yolo-FastestV2, YOLOX or NanoDet", DETECT (model), NULL),
  ppd_property_string (PROP_CONFIG, "config", "Config",
      "Darknet .cfg of model (default: the model's name with .cfg)", DETECT (config), NULL),
  ppd_property_number (PROP_CONFIDENCE, "confidence", "Confidence",
      "Lowest detection score kept (detector=dnn)", DETECT (confidence), 0, 1, DEFAULT_CONFIDENCE),
  ppd_property_number (PROP_NMS, "nms-threshold", "NMS threshold",
      "Overlap (IoU) above which the weaker of two boxes of a class is dropped "
      "(detector=dnn)", DETECT (nms), 0, 1, DEFAULT_NMS),
  ppd_property_number (PROP_ZOOM, "zoom", "Zoom",
      "For detector=dnn with the road known: search the region around the "
      "horizon a second time at this magnification (1/zoom of the frame), "
      "where far road users are too small for the network; 1: no second pass",
      DETECT (zoom), 1, 8, DEFAULT_ZOOM),
  ppd_property_number (PROP_MODEL_INPUT_SIZE, "model-input-size", "Model input size",
      "For detector=dnn: the side of the square the network runs at, a "
      "multiple of 32 (another fails the start with the reason); smaller is "
      "cheaper and misses more far objects; 0: the model's own",
      DETECT (model_input_size), 0, 1280, DEFAULT_MODEL_INPUT_SIZE),
  ppd_property_number (PROP_MIN_HEIGHT, "min-height", "Minimum height",
      "For the HOG detectors: the smallest object searched, in pixels; below "
      "the model's own size (96 for Dalal-Triggs, 72 for Daimler, 56 for "
      "vehicles) the frame is upsampled, at a cost; 0: the model's size",
      DETECT (min_height), 0, 1024, DEFAULT_MIN_HEIGHT),
  ppd_property_number (PROP_SCALE_STEP, "scale-step", "Scale step",
      "For the HOG detectors: window growth between searched sizes "
      "(vehicles use at least 1.1)", DETECT (scale_step), 1.01, 2.0, DEFAULT_SCALE_STEP),
  ppd_property_number (PROP_INTERVAL, "interval", "Interval",
      "Run the detector on every N-th frame (the others get no PpdObjectsMeta); "
      "0: auto, on a thread of its own, as often as it keeps up (see max-interval)",
      DETECT (interval), 0, 1000, DEFAULT_INTERVAL),
  ppd_property_number (PROP_MAX_INTERVAL, "max-interval", "Maximum interval",
      "With interval=0: detect at least every N-th frame, waiting for the "
      "detector when it is slower", DETECT (max_interval), 1, 1000, DEFAULT_MAX_INTERVAL),
  ppd_property_number (PROP_THREADS, "threads", "Threads",
      "Threads of OpenCV's parallel loops (the DNN's layers), set for the whole process "
      "when the element starts: -1 OpenCV's own setting left alone (every core); 0 one core "
      "fewer than the machine has with interval=0, for a detector that keeps up within "
      "max-interval on them (YOLOX at model-input-size=320), else OpenCV's own; N: N",
      DETECT (threads), -1, 256, DEFAULT_THREADS),
  ppd_property_boolean (PROP_GEOMETRY, "geometry", "Geometry",
      "Search and keep only boxes that a road user standing on the road can "
      "have (needs the ego-motion meta's homography)", DETECT (geometry), DEFAULT_GEOMETRY),
  ppd_property_string (PROP_VEHICLE_MODEL, "vehicle-model", "Vehicle model",
      "For the HOG detectors: the vehicle model ppd-train-detector wrote "
      "(default: the one that comes with ppd; \"\": pedestrians only)",
      DETECT (vehicle_model), NULL),
  ppd_property_boolean (PROP_INPAINTING_VERIFICATION, "inpainting-verification",
      "Inpainting verification",
      "Keep a pedestrian only if inpainting its box from the surroundings "
      "gives something unlike it (paper section 5, equation 4; about 1 CPU ms a "
      "candidate). Default: on for the HOG detectors (74.5 % of false "
      "pedestrians removed, 3.4 % of true ones lost on rendered drives), "
      "off for detector=dnn (YOLOX has few false ones and would lose "
      "8.4 % of true ones); see docs/detection.md",
      DETECT (inpainting_verification), DEFAULT_INPAINTING_VERIFICATION)
      .marking (DETECT (inpainting_verification_set)).read_by (read_inpainting_verification),
  ppd_property_number (PROP_INPAINTING_THRESHOLD, "inpainting-threshold", "Inpainting threshold",
      "Dissimilarity between a pedestrian box and its inpainting (1 - d of "
      "equation 4: 0 is the background itself) above which it is kept; "
      "0 keeps all but perfect copies of the background, 1 none",
      DETECT (inpainting_threshold), 0, 1, DEFAULT_INPAINTING_THRESHOLD),
};

/* Loads the detector when the element starts, so that a bad model fails the
 * state change with its reason instead of the first frame. */
static gboolean
gst_ppd_detect_start (GstBaseTransform * trans)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  ppd::det::RoadUserParams p;

  GST_OBJECT_LOCK (self);
  p.backend = self->backend == PPD_DETECT_BACKEND_DNN ? ppd::det::Backend::Dnn :
      self->backend == PPD_DETECT_BACKEND_HOG_DAIMLER ? ppd::det::Backend::HogDaimler :
      ppd::det::Backend::HogDalalTriggs;
  p.dnn.model = self->model ? self->model : "";
  p.dnn.config = self->config ? self->config : "";
  p.dnn.confidence = float (self->confidence);
  p.dnn.nms = float (self->nms);
  p.dnn.zoom = float (self->zoom);
  p.dnn.input_size = int (self->model_input_size);
  p.hog.min_object_height = self->min_height;
  p.hog.scale_step = self->scale_step;
  p.geometry = self->geometry;
  p.verify_pedestrians = inpainting_verification (self);
  p.inpainting.threshold = float (self->inpainting_threshold);
  const guint interval = self->interval, max_interval = self->max_interval;
  const gint threads = self->threads;
  const bool bundled = self->vehicle_model == NULL;
  p.vehicle_model = self->vehicle_model ? self->vehicle_model : "";
  GST_OBJECT_UNLOCK (self);

  /* The model trained by ppd-train-detector that comes with ppd: from the
   * source tree when uninstalled, else where meson installed it. */
  if (bundled && p.backend != ppd::det::Backend::Dnn) {
    p.vehicle_model = ppd_bundled_model ("vehicle-hog-svm.yaml");
    if (p.vehicle_model.empty ())
      GST_ELEMENT_WARNING (self, RESOURCE, NOT_FOUND,
          ("The bundled vehicle model is missing: detecting pedestrians only."),
          ("looked in %s and %s", PPD_BUNDLED_MODEL_DIRS));
  }

  if (p.backend == ppd::det::Backend::Dnn && p.dnn.model.empty ()) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("detector=dnn needs a model file (model=)."), (NULL));
    return FALSE;
  }
  auto *st = new DetectState ();
  try {
    st->detector = std::make_unique<ppd::det::RoadUserDetector>(p);
  } catch (const std::exception & e) {
    delete st;
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ, ("Cannot load the detector: %s", e.what ()),
        (NULL));
    return FALSE;
  }
  /* One setting for the whole process: OpenCV has no per-call count. With
   * TBB (Debian's OpenCV) a change rebuilds OpenCV's pool, so it is made
   * only when the count differs, and undone at stop if nobody changed it since. */
  if (threads >= 0) {
    const int n = ppd::det::detectorThreads (threads, interval == 0, cv::getNumberOfCPUs ());
    g_mutex_lock (&opencv_threads_lock);
    const int before = cv::getNumThreads ();
    if (n > 0 && n != before) {
      cv::setNumThreads (n);
      st->opencv_threads_before = before;
      st->opencv_threads_set = n;
      GST_INFO_OBJECT (self, "OpenCV threads: %d (were %d)", n, before);
    }
    g_mutex_unlock (&opencv_threads_lock);
  }
  st->detector_name = g_quark_from_string (st->detector->name ());
  st->interval = interval;
  st->max_interval = max_interval;
  st->since_detection = max_interval;  /* the first frame is detected */
  if (interval == 0) {
    st->worker = std::make_unique<ppd::det::DetectionWorker> ();
    GST_INFO_OBJECT (self, "detector %s, as often as it can, at least every %u frame(s)",
        st->detector->name (), max_interval);
  } else {
    GST_INFO_OBJECT (self, "detector %s, every %u frame(s)", st->detector->name (), interval);
  }
  delete self->state;
  self->state = st;
  return TRUE;
}

static gboolean
gst_ppd_detect_stop (GstBaseTransform * trans)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  const int before = self->state ? self->state->opencv_threads_before : -1;
  const int set = self->state ? self->state->opencv_threads_set : -1;
  delete self->state;  /* the worker, and its forward pass, first */
  self->state = NULL;
  if (set > 0) {
    g_mutex_lock (&opencv_threads_lock);
    if (cv::getNumThreads () == set)
      cv::setNumThreads (before);
    g_mutex_unlock (&opencv_threads_lock);
  }
  return TRUE;
}

/* The frame as grey (always) and BGR (when the backend wants colour),
 * without copies where the frame already is one of them. */
static void
frame_images (GstVideoFrame * frame, bool colour, DetectState * st, cv::Mat & bgr, cv::Mat & gray)
{
  if (ppd_frame_has_luma (frame)) {
    gray = ppd_frame_luma (frame, st->scratch);
    bgr = colour ? ppd_frame_bgr (frame, st->scratch) : st->scratch.bgr;
    return;
  }
  bgr = ppd_frame_bgr (frame, st->scratch);
  cv::cvtColor (bgr, st->scratch.grey, cv::COLOR_BGR2GRAY);
  gray = st->scratch.grey;
}

/* The road, as ppdodometry saw it, mapped to a w x h frame; false (and a
 * warning, once) without one. */
static bool
frame_road (GstPpdDetect * self, DetectState * st, GstBuffer * buf, int w, int h,
    ppd::GroundPlane & road)
{
  if (ppd_lib_road (ppd_buffer_get_ego_motion_meta (buf), w, h, road))
    return true;
  if (!st->warned_no_road) {
    st->warned_no_road = true;
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("No ground homography on the video (put ppdodometry before ppddetect): "
            "detections get no road positions and the search is not constrained."), (NULL));
  }
  return false;
}

/* The frame's detections as a PpdObjectsMeta and ROI metas on `buf` (writable). */
static void
attach_objects (GstPpdDetect * self, DetectState * st, GstBuffer * buf,
    const std::vector<ppd::det::Detection> & found)
{
  PpdObjectsMeta *meta = ppd_buffer_add_objects_meta (buf);
  guint id = 0;
  for (const ppd::det::Detection & d : found) {
    const PpdObject o = ppd_meta_object (d, id++, st->detector_name);
    ppd_objects_meta_add_object (meta, &o);
  }
  ppd_buffer_add_objects_roi_metas (buf, meta);
}

/* Detects a mapped frame into st->found (on the worker, if there is one). */
static void
detect_frame (GstPpdDetect * self, DetectState * st, GstVideoFrame * frame,
    const ppd::GroundPlane * road)
{
  cv::Mat bgr, gray;
  frame_images (frame, st->detector->needsColour (), st, bgr, gray);
  st->detector->detect (bgr, gray, road, st->found);
  GST_LOG_OBJECT (self, "%zu detection(s), %d impossible on the road, "
      "%d of %d pedestrian(s) background by inpainting", st->found.size (),
      st->detector->rejectedByGeometry (), st->detector->rejectedByInpainting (),
      st->detector->verified ());
}

static GstFlowReturn
gst_ppd_detect_transform_frame_ip (GstVideoFilter * filter, GstVideoFrame * frame)
{
  GstPpdDetect *self = GST_PPD_DETECT (filter);
  DetectState *st = self->state;
  GstBuffer *buf = frame->buffer;

  if (!st)
    return GST_FLOW_NOT_NEGOTIATED;
  if (st->frames++ % st->interval != 0)
    return GST_FLOW_OK;

  ppd::GroundPlane road;
  const bool have_road = frame_road (self, st, buf, GST_VIDEO_FRAME_WIDTH (frame),
      GST_VIDEO_FRAME_HEIGHT (frame), road);
  try {
    detect_frame (self, st, frame, have_road ? &road : nullptr);
  } catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Detection failed."), ("%s", e.what ()));
    return GST_FLOW_ERROR;
  }
  attach_objects (self, st, buf, st->found);
  return GST_FLOW_OK;
}

/* interval=0: the frame is held until it may leave (generate_output); it
 * is handed to the worker when the worker is idle, or when max-interval
 * frames have passed without a detection (waiting for the worker). */
static GstFlowReturn
gst_ppd_detect_submit_input_buffer (GstBaseTransform * trans, gboolean is_discont,
    GstBuffer * input)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  DetectState *st = self->state;
  if (!st || st->interval != 0)
    return GST_BASE_TRANSFORM_CLASS (gst_ppd_detect_parent_class)->submit_input_buffer (trans,
        is_discont, input);

  HeldFrame held = { input, nullptr };
  if (++st->since_detection >= st->max_interval || !st->worker->busy ()) {
    const GstVideoInfo info = GST_VIDEO_FILTER (self)->in_info;
    ppd::GroundPlane road;
    const bool have_road = frame_road (self, st, input, GST_VIDEO_INFO_WIDTH (&info),
        GST_VIDEO_INFO_HEIGHT (&info), road);
    /* The held frame's reference keeps the buffer until its ticket is done;
     * only the worker reads it meanwhile. */
    held.ticket = st->worker->start ([self, st, input, info, road, have_road] (
            std::vector<ppd::det::Detection> & found) {
      GstVideoFrame frame;
      if (!gst_video_frame_map (&frame, &info, input, GST_MAP_READ))
        throw std::runtime_error ("cannot map the frame");
      try {
        detect_frame (self, st, &frame, have_road ? &road : nullptr);
      } catch (...) {
        gst_video_frame_unmap (&frame);
        throw;
      }
      gst_video_frame_unmap (&frame);
      found.swap (st->found);
    });
    st->since_detection = 0;
  }
  st->held.push_back (held);
  return GST_FLOW_OK;
}

/* The rate the worker reached since the last report. */
static void
post_rate (GstPpdDetect * self, DetectState * st)
{
  if (st->report_frames == 0)
    return;
  const double mean_interval = st->report_detections ?
      double (st->report_frames) / st->report_detections : 0;
  const double detect_ms = st->report_detections ? st->report_ms / st->report_detections : 0;
  GST_DEBUG_OBJECT (self, "%u frames, %u detected (every %.2f), %.1f ms a detection",
      st->report_frames, st->report_detections, mean_interval, detect_ms);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self), gst_structure_new ("ppd-detect-rate",
              "frames", G_TYPE_UINT, st->report_frames,
              "detections", G_TYPE_UINT, st->report_detections,
              "mean-interval", G_TYPE_DOUBLE, mean_interval,
              "detect-ms", G_TYPE_DOUBLE, detect_ms, NULL)));
  st->report_frames = st->report_detections = 0;
  st->report_ms = 0;
}

/* Once a second of stream. */
static void
report_rate (GstPpdDetect * self, DetectState * st, GstBuffer * buf)
{
  const GstClockTime pts = GST_BUFFER_PTS (buf);
  if (!GST_CLOCK_TIME_IS_VALID (pts))
    return;
  if (!GST_CLOCK_TIME_IS_VALID (st->report_start) || pts < st->report_start)
    st->report_start = pts;
  if (pts - st->report_start < GST_SECOND)
    return;
  post_rate (self, st);
  st->report_start = pts;
}

/* The oldest held frame, out (its detections attached): it must be ready. */
static GstFlowReturn
release_front (GstPpdDetect * self, DetectState * st, GstBuffer ** outbuf)
{
  HeldFrame f = st->held.front ();
  st->held.pop_front ();
  GstBuffer *buf = f.buffer;
  if (f.ticket) {
    if (!f.ticket->error.empty ()) {
      GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Detection failed."), ("%s",
              f.ticket->error.c_str ()));
      gst_buffer_unref (buf);
      return GST_FLOW_ERROR;
    }
    buf = gst_buffer_make_writable (buf);
    attach_objects (self, st, buf, f.ticket->found);
    st->report_detections++;
    st->report_ms += f.ticket->wall_ms;
  }
  st->report_frames++;
  report_rate (self, st, buf);
  *outbuf = buf;
  return GST_FLOW_OK;
}

/* interval=0: the held frames that may leave, in order, one a call. */
static GstFlowReturn
gst_ppd_detect_generate_output (GstBaseTransform * trans, GstBuffer ** outbuf)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  DetectState *st = self->state;
  if (!st || st->interval != 0)
    return GST_BASE_TRANSFORM_CLASS (gst_ppd_detect_parent_class)->generate_output (trans,
        outbuf);
  *outbuf = NULL;
  if (st->held.empty () || (st->held.front ().ticket
          && !st->worker->ready (*st->held.front ().ticket)))
    return GST_FLOW_OK;
  return release_front (self, st, outbuf);
}

/* Every held frame out, once the worker is done (before a serialized event
 * or query, so that they keep their order). */
static GstFlowReturn
drain (GstPpdDetect * self, DetectState * st)
{
  st->worker->waitIdle ();
  GstFlowReturn ret = GST_FLOW_OK;
  while (!st->held.empty ()) {
    GstBuffer *buf = NULL;
    if (ret == GST_FLOW_OK)
      ret = release_front (self, st, &buf);
    else {
      buf = st->held.front ().buffer;
      st->held.pop_front ();
    }
    if (ret == GST_FLOW_OK)
      ret = gst_pad_push (GST_BASE_TRANSFORM_SRC_PAD (self), buf);
    else if (buf)
      gst_buffer_unref (buf);
  }
  return ret;
}

static void
discard_held (DetectState * st)
{
  st->worker->waitIdle ();
  for (HeldFrame & f : st->held)
    gst_buffer_unref (f.buffer);
  st->held.clear ();
  st->since_detection = st->max_interval;
  st->report_start = GST_CLOCK_TIME_NONE;
  st->report_frames = st->report_detections = 0;
  st->report_ms = 0;
}

static gboolean
gst_ppd_detect_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  DetectState *st = self->state;
  if (st && st->interval == 0) {
    if (GST_EVENT_TYPE (event) == GST_EVENT_FLUSH_STOP)
      discard_held (st);
    else if (GST_EVENT_IS_SERIALIZED (event))
      drain (self, st);
    if (GST_EVENT_TYPE (event) == GST_EVENT_EOS)
      post_rate (self, st);  /* the last part second */
  }
  return GST_BASE_TRANSFORM_CLASS (gst_ppd_detect_parent_class)->sink_event (trans, event);
}

/* A refused format or size: say which and why before the upstream element
 * reports the failed negotiation. With interval=0: a drain query drains the
 * held frames, and the latency query counts the frames held. */
static gboolean
gst_ppd_detect_query (GstBaseTransform * trans, GstPadDirection direction,
    GstQuery * query)
{
  GstPpdDetect *self = GST_PPD_DETECT (trans);
  DetectState *st = self->state;
  if (direction == GST_PAD_SINK && GST_QUERY_TYPE (query) == GST_QUERY_DRAIN && st
      && st->interval == 0)
    drain (self, st);
  const gboolean ret = ppd_caps_transform_query (trans,
      GST_BASE_TRANSFORM_CLASS (gst_ppd_detect_parent_class), direction, query);
  if (ret && direction == GST_PAD_SRC && GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    GST_OBJECT_LOCK (self);
    const guint interval = self->interval, max_interval = self->max_interval;
    GST_OBJECT_UNLOCK (self);
    const GstVideoInfo *info = &GST_VIDEO_FILTER (self)->in_info;
    if (interval == 0 && GST_VIDEO_INFO_FPS_N (info) > 0) {
      /* A frame waits at most for the frames of one detection, which come
       * at most max-interval apart. */
      gboolean live;
      GstClockTime min, max;
      gst_query_parse_latency (query, &live, &min, &max);
      const GstClockTime held = gst_util_uint64_scale_int (GST_SECOND * (max_interval + 1),
          GST_VIDEO_INFO_FPS_D (info), GST_VIDEO_INFO_FPS_N (info));
      gst_query_set_latency (query, live, min + held,
          GST_CLOCK_TIME_IS_VALID (max) ? max + held : max);
    }
  }
  return ret;
}

static void
gst_ppd_detect_class_init (GstPpdDetectClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);

  ppd_properties_install (gobject_class, properties, PPD_PROPERTY_READY);
  gobject_class->finalize = ppd_properties_finalize_deleting < &GstPpdDetect::state >;

  ppd_element_class_describe (element_class, "ppd road-user detector", "Filter/Analyzer/Video",
      "Detects pedestrians and vehicles and attaches PpdObjectsMeta with their road positions",
      &sink_template, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_ppd_detect_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_ppd_detect_stop);
  trans_class->query = GST_DEBUG_FUNCPTR (gst_ppd_detect_query);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_ppd_detect_sink_event);
  trans_class->submit_input_buffer = GST_DEBUG_FUNCPTR (gst_ppd_detect_submit_input_buffer);
  trans_class->generate_output = GST_DEBUG_FUNCPTR (gst_ppd_detect_generate_output);
  filter_class->transform_frame_ip = GST_DEBUG_FUNCPTR (gst_ppd_detect_transform_frame_ip);

  gst_type_mark_as_plugin_api (ppd_detect_backend_get_type (), (GstPluginAPIFlags) 0);
  GST_DEBUG_CATEGORY_INIT (gst_ppd_detect_debug, "ppddetect", 0, "ppd road-user detector");
}

static void
gst_ppd_detect_init (GstPpdDetect * self)
{
  ppd_properties_init (self);
}
