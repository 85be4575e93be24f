/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* A mapped GstVideoFrame as OpenCV images, written once for the analysis
 * elements: a plane without copying it, the grey (luma) picture, and any
 * region in BGR, I420 and NV12 repacked the way OpenCV converts them.
 * ppddetect reads whole frames through it, ppdtrack the regions its visual
 * trackers search, ppdodometry the luma, ppdsimsrc writes its planes. */
#pragma once

#include <gst/video/video.h>

#include <opencv2/core.hpp>

/* Conversions kept between frames, so that a frame allocates nothing once
 * the sizes settle. One per streaming thread (or per worker). */
struct PpdFrameScratch {
  cv::Mat yuv;   /* I420 repacked: the three planes one after another */
  cv::Mat bgr;   /* a YUV region converted */
  cv::Mat out;   /* a packed RGB or grey region converted */
  cv::Mat grey;  /* a colour frame's grey, or YUY2/UYVY's luma */
};

/* Plane `p` of a mapped frame as `rows` x `cols` elements of `type`, with
 * the frame's stride; not copied (writing it writes the frame). */
cv::Mat ppd_frame_plane (GstVideoFrame * frame, int p, int type, int rows, int cols);

/* TRUE when the frame's format carries the grey picture as its own samples:
 * GRAY8, the planar and semi-planar YUV formats, YUY2 and UYVY. */
gboolean ppd_frame_has_luma (GstVideoFrame * frame);

/* The luma of a frame ppd_frame_has_luma() is TRUE for: the first plane, not
 * copied; YUY2 and UYVY's luma samples, extracted into `s.grey`. */
cv::Mat ppd_frame_luma (GstVideoFrame * frame, PpdFrameScratch & s);

/* Region `r` of the frame in BGR, for I420, NV12, GRAY8, BGR, RGB, BGRx,
 * BGRA, RGBx and RGBA: the frame itself for BGR, else converted into `s`.
 * YUV regions are converted from even coordinates (chroma is subsampled
 * 2x2); an odd last row or column of the frame repeats its neighbour. */
cv::Mat ppd_frame_bgr (GstVideoFrame * frame, const cv::Rect & r, PpdFrameScratch & s);

/* The whole frame in BGR, as ppd_frame_bgr(). */
cv::Mat ppd_frame_bgr (GstVideoFrame * frame, PpdFrameScratch & s);
