/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdframe.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

cv::Mat
ppd_frame_plane (GstVideoFrame * frame, int p, int type, int rows, int cols)
{
  return cv::Mat (rows, cols, type, GST_VIDEO_FRAME_PLANE_DATA (frame, p),
      GST_VIDEO_FRAME_PLANE_STRIDE (frame, p));
}

gboolean
ppd_frame_has_luma (GstVideoFrame * frame)
{
  const GstVideoFormatInfo *f = frame->info.finfo;
  return GST_VIDEO_FORMAT_INFO_IS_GRAY (f) || GST_VIDEO_FORMAT_INFO_IS_YUV (f);
}

cv::Mat
ppd_frame_luma (GstVideoFrame * frame, PpdFrameScratch & s)
{
  const int w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  const GstVideoFormat f = GST_VIDEO_FRAME_FORMAT (frame);
  if (f == GST_VIDEO_FORMAT_YUY2 || f == GST_VIDEO_FORMAT_UYVY) {
    cv::extractChannel (ppd_frame_plane (frame, 0, CV_8UC2, h, w), s.grey,
        f == GST_VIDEO_FORMAT_YUY2 ? 0 : 1);
    return s.grey;
  }
  return ppd_frame_plane (frame, 0, CV_8UC1, h, w);
}

/* A region of an I420 or NV12 frame in BGR. */
static cv::Mat
yuv_region (GstVideoFrame * frame, const cv::Rect & r, PpdFrameScratch & s)
{
  const int w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  const int cw = (w + 1) / 2, ch = (h + 1) / 2;
  const int x0 = r.x & ~1, y0 = r.y & ~1;
  const int x1 = std::min ((r.x + r.width + 1) & ~1, w & ~1);
  const int y1 = std::min ((r.y + r.height + 1) & ~1, h & ~1);
  const int ew = x1 - x0, eh = y1 - y0;
  if (ew < 2 || eh < 2) {
    s.out = cv::Mat (r.size (), CV_8UC3, cv::Scalar::all (0));
    return s.out;
  }
  const cv::Mat y = ppd_frame_plane (frame, 0, CV_8UC1, h, w) (cv::Rect (x0, y0, ew, eh));
  const cv::Rect c (x0 / 2, y0 / 2, ew / 2, eh / 2);
  if (GST_VIDEO_FRAME_FORMAT (frame) == GST_VIDEO_FORMAT_NV12) {
    cv::cvtColorTwoPlane (y, ppd_frame_plane (frame, 1, CV_8UC2, ch, cw) (c), s.bgr,
        cv::COLOR_YUV2BGR_NV12);
  } else {
    /* I420 as OpenCV wants it: the three planes one after another. */
    s.yuv.create (eh + eh / 2, ew, CV_8UC1);
    y.copyTo (s.yuv.rowRange (0, eh));
    ppd_frame_plane (frame, 1, CV_8UC1, ch, cw) (c).copyTo (cv::Mat (eh / 2, ew / 2, CV_8UC1,
            s.yuv.ptr (eh)));
    ppd_frame_plane (frame, 2, CV_8UC1, ch, cw) (c).copyTo (cv::Mat (eh / 2, ew / 2, CV_8UC1,
            s.yuv.ptr (eh) + (eh / 2) * (ew / 2)));
    cv::cvtColor (s.yuv, s.bgr, cv::COLOR_YUV2BGR_I420);
  }
  /* An odd last row or column of the frame: repeat its neighbour. */
  const int right = std::max (0, r.x + r.width - x1), bottom = std::max (0, r.y + r.height - y1);
  if (right || bottom)
    cv::copyMakeBorder (s.bgr, s.bgr, 0, bottom, 0, right, cv::BORDER_REPLICATE);
  return s.bgr (cv::Rect (r.x - x0, r.y - y0, r.width, r.height));
}

cv::Mat
ppd_frame_bgr (GstVideoFrame * frame, const cv::Rect & r, PpdFrameScratch & s)
{
  const int w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  switch (GST_VIDEO_FRAME_FORMAT (frame)) {
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_NV12:
      return yuv_region (frame, r, s);
    case GST_VIDEO_FORMAT_BGR:
      return ppd_frame_plane (frame, 0, CV_8UC3, h, w) (r);
    case GST_VIDEO_FORMAT_GRAY8:
      cv::cvtColor (ppd_frame_plane (frame, 0, CV_8UC1, h, w) (r), s.out, cv::COLOR_GRAY2BGR);
      break;
    case GST_VIDEO_FORMAT_RGB:
      cv::cvtColor (ppd_frame_plane (frame, 0, CV_8UC3, h, w) (r), s.out, cv::COLOR_RGB2BGR);
      break;
    case GST_VIDEO_FORMAT_BGRx:
    case GST_VIDEO_FORMAT_BGRA:
      cv::cvtColor (ppd_frame_plane (frame, 0, CV_8UC4, h, w) (r), s.out, cv::COLOR_BGRA2BGR);
      break;
    default: /* RGBx, RGBA */
      cv::cvtColor (ppd_frame_plane (frame, 0, CV_8UC4, h, w) (r), s.out, cv::COLOR_RGBA2BGR);
      break;
  }
  return s.out;
}

cv::Mat
ppd_frame_bgr (GstVideoFrame * frame, PpdFrameScratch & s)
{
  return ppd_frame_bgr (frame, cv::Rect (0, 0, GST_VIDEO_FRAME_WIDTH (frame),
          GST_VIDEO_FRAME_HEIGHT (frame)), s);
}
