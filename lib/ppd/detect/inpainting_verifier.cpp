#include "ppd/detect/inpainting_verifier.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/xphoto.hpp>

#include <algorithm>
#include <climits>
#include <cmath>

namespace ppd::det {

const char* inpaintMethodName(InpaintMethod m) {
  switch (m) {
    case InpaintMethod::Exemplar: return "exemplar";
    case InpaintMethod::Telea: return "telea";
    case InpaintMethod::NavierStokes: return "navier-stokes";
    case InpaintMethod::ShiftMap: return "shift-map";
  }
  return "?";
}

InpaintingVerifier::InpaintingVerifier(const InpaintingParams& params) : p_(params) {
  p_.working_height = std::max(p_.working_height, 8);
  p_.shift_radius = std::max(p_.shift_radius, 0);
  p_.patch = std::max(p_.patch | 1, 3);  // odd: a patch has a centre
}

cv::Mat InpaintingVerifier::shapeWeight(cv::Size size, bool prior) {
  cv::Mat w(size, CV_32F, cv::Scalar(1));
  if (!prior || size.area() == 0) return w;
  // A standing person's half-width across the box, as a fraction of the box
  // width, from the top down: head, neck, shoulders, hips, legs apart. The
  // weight falls off across as a Gaussian of that spread, so the body axis
  // counts most and the box's sides, background even for a real person, least.
  static const float kRow[] = {0.0f, 0.12f, 0.18f, 0.25f, 0.55f, 1.0f};
  static const float kHalf[] = {0.10f, 0.13f, 0.12f, 0.32f, 0.28f, 0.30f};
  double sum = 0;
  for (int y = 0; y < size.height; y++) {
    const float v = (y + 0.5f) / float(size.height);
    int i = 0;
    while (i + 2 < int(std::size(kRow)) && v > kRow[i + 1]) i++;
    const float t = std::clamp((v - kRow[i]) / (kRow[i + 1] - kRow[i]), 0.0f, 1.0f);
    const float half = kHalf[i] + t * (kHalf[i + 1] - kHalf[i]);
    float* row = w.ptr<float>(y);
    for (int x = 0; x < size.width; x++) {
      const float u = ((x + 0.5f) / float(size.width) - 0.5f) / half;
      row[x] = std::exp(-0.5f * u * u);
      sum += row[x];
    }
  }
  w *= double(size.area()) / sum;  // mean 1: d stays in [0, 1]
  return w;
}

float InpaintingVerifier::dissimilarity(const cv::Mat& image, const cv::Rect& box) {
  CV_Assert(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3));
  const cv::Rect frame(0, 0, image.cols, image.rows);
  const cv::Rect b = box & frame;
  if (b.width < 2 || b.height < 2) return 1.0f;
  const int m = std::max(1, int(std::lround(p_.margin * b.height)));
  const cv::Rect ctx = cv::Rect(b.x - m, b.y - m, b.width + 2 * m, b.height + 2 * m) & frame;
  if (ctx == b) return 1.0f;  // the box is the whole frame: no context

  const double scale = double(p_.working_height) / b.height;
  const cv::Size size(std::max(1, int(std::lround(ctx.width * scale))), std::max(1, int(std::lround(ctx.height * scale))));
  cv::resize(image(ctx), original_, size, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  const int x0 = int(std::lround((b.x - ctx.x) * scale)), y0 = int(std::lround((b.y - ctx.y) * scale));
  const int x1 = int(std::lround((b.x + b.width - ctx.x) * scale)), y1 = int(std::lround((b.y + b.height - ctx.y) * scale));
  hole_ = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)) & cv::Rect(cv::Point(), size);
  if (hole_.area() == 0 || hole_.size() == size) return 1.0f;
  mask_.create(size, CV_8U);
  mask_.setTo(0);
  mask_(hole_).setTo(255);
  inpaint();
  if (weight_.size() != hole_.size()) weight_ = shapeWeight(hole_.size(), p_.shape_prior);
  return 1.0f - similarity();
}

void InpaintingVerifier::inpaint() {
  switch (p_.method) {
    case InpaintMethod::Exemplar:
      inpaintExemplar();
      return;
    case InpaintMethod::Telea:
    case InpaintMethod::NavierStokes:
      cv::inpaint(original_, mask_, inpainted_, 3.0, p_.method == InpaintMethod::Telea ? cv::INPAINT_TELEA : cv::INPAINT_NS);
      return;
    case InpaintMethod::ShiftMap: {
      // xphoto wants the valid pixels marked, and colour as Lab.
      cv::compare(mask_, 0, valid_, cv::CMP_EQ);
      if (original_.channels() == 3) {
        cv::cvtColor(original_, scratch_, cv::COLOR_BGR2Lab);
        cv::xphoto::inpaint(scratch_, valid_, inpainted_, cv::xphoto::INPAINT_SHIFTMAP);
        cv::cvtColor(inpainted_, inpainted_, cv::COLOR_Lab2BGR);
      } else {
        cv::xphoto::inpaint(original_, valid_, inpainted_, cv::xphoto::INPAINT_SHIFTMAP);
      }
      return;
    }
  }
}

// Onion-peel exemplar inpainting: the unknown pixels on the hole's edge with
// the most known pixels around them go first; each gets the context patch
// that best matches (sum of squared differences over its known pixels), and
// the patch's pixels fill every still-unknown pixel it covers. This is
// Criminisi et al.'s fill without the isophote term, which matters for long
// structures through big holes; these holes are a few patches across.
void InpaintingVerifier::inpaintExemplar() {
  original_.copyTo(inpainted_);
  const int P = p_.patch, half = P / 2, cn = original_.channels();
  const cv::Size size = original_.size();
  // Candidate patches: every patch of pure context, thinned evenly to at
  // most kSources: the search over them is the cost of the fill.
  sources_.clear();
  for (int y = 0; y + P <= size.height; y++)
    for (int x = 0; x + P <= size.width; x++)
      if ((cv::Rect(x, y, P, P) & hole_).area() == 0) sources_.emplace_back(x, y);
  if (sources_.empty() || P > size.width || P > size.height) {
    cv::inpaint(original_, mask_, inpainted_, 3.0, cv::INPAINT_TELEA);  // context thinner than a patch
    return;
  }
  constexpr std::size_t kSources = 400;
  if (sources_.size() > kSources) {
    const std::size_t step = (sources_.size() + kSources - 1) / kSources;
    std::size_t k = 0;
    for (std::size_t i = 0; i < sources_.size(); i += step) sources_[k++] = sources_[i];
    sources_.resize(k);
  }
  mask_.copyTo(scratch_);  // 255: still unknown
  const auto unknown = [&](int x, int y) { return scratch_.at<uchar>(y, x) != 0; };
  for (;;) {
    front_.clear();
    for (int y = hole_.y; y < hole_.y + hole_.height; y++)
      for (int x = hole_.x; x < hole_.x + hole_.width; x++)
        if (unknown(x, y) && ((x > 0 && !unknown(x - 1, y)) || (x + 1 < size.width && !unknown(x + 1, y)) ||
                              (y > 0 && !unknown(x, y - 1)) || (y + 1 < size.height && !unknown(x, y + 1))))
          front_.emplace_back(x, y, 0);
    if (front_.empty()) break;
    // Known pixels around each front pixel: the most constrained go first.
    for (cv::Point3i& f : front_) {
      int known = 0;
      for (int y = std::max(0, f.y - half); y <= std::min(size.height - 1, f.y + half); y++)
        for (int x = std::max(0, f.x - half); x <= std::min(size.width - 1, f.x + half); x++) known += !unknown(x, y);
      f.z = known;
    }
    std::sort(front_.begin(), front_.end(), [](const cv::Point3i& a, const cv::Point3i& b) { return a.z > b.z; });
    for (const cv::Point3i& f : front_) {
      if (!unknown(f.x, f.y)) continue;  // filled by an earlier patch
      const int tx = std::clamp(f.x - half, 0, size.width - P), ty = std::clamp(f.y - half, 0, size.height - P);
      long best = LONG_MAX;
      cv::Point from = sources_.front();
      for (const cv::Point& s : sources_) {
        long ssd = 0;
        for (int dy = 0; dy < P && ssd < best; dy++) {
          const uchar* t = inpainted_.ptr(ty + dy) + tx * cn;
          const uchar* o = inpainted_.ptr(s.y + dy) + s.x * cn;
          const uchar* u = scratch_.ptr(ty + dy) + tx;
          for (int dx = 0; dx < P; dx++)
            if (!u[dx])
              for (int c = 0; c < cn; c++) {
                const int d = int(t[dx * cn + c]) - int(o[dx * cn + c]);
                ssd += d * d;
              }
        }
        if (ssd < best) {
          best = ssd;
          from = s;
        }
      }
      for (int dy = 0; dy < P; dy++) {
        uchar* t = inpainted_.ptr(ty + dy) + tx * cn;
        const uchar* o = inpainted_.ptr(from.y + dy) + from.x * cn;
        uchar* u = scratch_.ptr(ty + dy) + tx;
        for (int dx = 0; dx < P; dx++)
          if (u[dx]) {
            for (int c = 0; c < cn; c++) t[dx * cn + c] = o[dx * cn + c];
            u[dx] = 0;
          }
      }
    }
  }
}

// Equation 4 over the hole: the weighted share of inpainted pixels that some
// original pixel within shift_radius matches in every channel.
float InpaintingVerifier::similarity() {
  const int r = p_.shift_radius, tol = p_.pixel_tolerance, cn = original_.channels();
  const cv::Size size = original_.size();
  double sum = 0;
  for (int y = 0; y < hole_.height; y++) {
    const int py = hole_.y + y;
    const uchar* in = inpainted_.ptr(py);
    const float* w = weight_.ptr<float>(y);
    for (int x = 0; x < hole_.width; x++) {
      const int px = hole_.x + x;
      const uchar* a = in + px * cn;
      bool match = false;
      for (int qy = std::max(0, py - r); qy <= std::min(size.height - 1, py + r) && !match; qy++) {
        const uchar* row = original_.ptr(qy);
        for (int qx = std::max(0, px - r); qx <= std::min(size.width - 1, px + r) && !match; qx++) {
          const uchar* o = row + qx * cn;
          int d = 0;
          for (int c = 0; c < cn; c++) d = std::max(d, std::abs(int(a[c]) - int(o[c])));
          match = d <= tol;
        }
      }
      if (match) sum += w[x];
    }
  }
  return float(sum / hole_.area());
}

}  // namespace ppd::det
