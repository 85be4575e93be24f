#include "ppd/sim/renderer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace ppd::sim {

namespace {

// ---- small geometry ----------------------------------------------------------

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, double k) { return {a.x * k, a.y * k, a.z * k}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

inline uint64_t hash64(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}
// A uniform number in [0, 1) that depends only on its arguments.
inline double hashUnit(uint64_t seed, int64_t a, int64_t b = 0, int64_t c = 0) {
  uint64_t h = hash64(seed ^ hash64(uint64_t(a) * 0x9e3779b97f4a7c15ull ^
                                    hash64(uint64_t(b) + 0x632be59bd9b4e019ull) ^
                                    hash64(uint64_t(c) * 0x94d049bb133111ebull)));
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

inline double clamp01(double v) { return v < 0 ? 0 : v > 1 ? 1 : v; }
// floor() without the libm call that baseline x86-64 makes of std::floor; the
// shaders call it several times a pixel. Valid for |x| < 2^62.
inline double fastFloor(double x) {
  const double t = double(int64_t(x));
  return t > x ? t - 1.0 : t;
}
// The size of a pixel on a surface, in metres, with its inverse: the shaders
// work out edge coverage several times a pixel, and multiply rather than divide.
struct Foot {
  double m = 1e-3, inv = 1e3;
  static Foot of(double metres) {
    const double f = std::max(metres, 1e-6);
    return {f, 1.0 / f};
  }
  // The same pixel measured in units of `unit` metres.
  Foot in(double unit) const { return {m / unit, inv * unit}; }
};

// Fraction of a pixel (centred at x) inside [lo, hi]: anti-aliased edges.
inline double coverage(double x, double lo, double hi, Foot f) {
  return clamp01((x - lo) * f.inv + 0.5) * clamp01((hi - x) * f.inv + 0.5);
}
// A repeat length with its inverse (shaders test patterns every pixel).
struct Period {
  double len = 1, inv = 1;
  Period(double l) : len(l), inv(1.0 / l) {}  // NOLINT: implicit from metres on purpose
};

// Same for a pattern repeating every `period`, with the band [lo, hi] in each period.
inline double periodic(double x, Period period, double lo, double hi, Foot foot) {
  if (foot.m > 0.5 * period.len) return (hi - lo) * period.inv;  // too fine to resolve: its mean
  const double m = x - period.len * fastFloor(x * period.inv);
  return std::max(coverage(m, lo, hi, foot), coverage(m + period.len, lo, hi, foot));
}

struct Bgr {
  float b = 0, g = 0, r = 0;
};
inline Bgr mix(Bgr a, Bgr b, double t) {
  return {float(a.b + (b.b - a.b) * t), float(a.g + (b.g - a.g) * t), float(a.r + (b.r - a.r) * t)};
}
inline Bgr scale(Bgr a, double k) { return {float(a.b * k), float(a.g * k), float(a.r * k)}; }
inline Bgr fromRgb(uint32_t rgb) {
  return {float(rgb & 255), float((rgb >> 8) & 255), float((rgb >> 16) & 255)};
}
inline cv::Vec3b toPixel(Bgr c) {
  return {cv::saturate_cast<uchar>(c.b), cv::saturate_cast<uchar>(c.g), cv::saturate_cast<uchar>(c.r)};
}

// ---- textures ------------------------------------------------------------------

// Fraction of a vehicle photo's height below the car's wheels: the median
// bottom of YOLOX-nano's car box on the held-out crops of shared/data/crops
// is at 0.952 of the photo's height (110 of 149 crops found; 10 % of the
// photos end above 0.81, so a detector sees some cars end higher).
constexpr double kCropRoadMargin = 0.048;

// A tileable grey noise texture with a mip pyramid, sampled bilinearly in metres.
class NoiseTexture {
 public:
  NoiseTexture(uint64_t seed, int size, double texel_m, std::initializer_list<std::pair<double, double>> octaves)
      : texel_(texel_m) {
    cv::Mat1f acc(size, size, 0.0f);
    cv::RNG rng(seed);
    for (auto [sigma, weight] : octaves) {
      cv::Mat1f n(size, size);
      rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
      if (sigma > 0) {
        const int pad = int(std::ceil(3 * sigma)) + 1;
        cv::Mat1f big;
        cv::copyMakeBorder(n, big, pad, pad, pad, pad, cv::BORDER_WRAP);
        cv::GaussianBlur(big, big, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
        n = big(cv::Rect(pad, pad, size, size)).clone();
      }
      cv::Scalar mean, sd;
      cv::meanStdDev(n, mean, sd);
      acc += (n - mean[0]) * (weight / std::max(1e-9, sd[0]));
    }
    levels_.push_back(acc);
    while (levels_.back().rows > 1) {
      cv::Mat1f half;
      cv::resize(levels_.back(), half, cv::Size(levels_.back().cols / 2, levels_.back().rows / 2), 0, 0,
                 cv::INTER_AREA);
      levels_.push_back(half);
    }
  }

  // Value near 0 with unit-ish spread, at (u, v) metres, blurred to `foot` metres per pixel.
  float sample(double u, double v, Foot foot) const {
    int level = 0;
    double texel = texel_;
    while (level + 1 < int(levels_.size()) && texel * 2 <= foot.m) {
      level++;
      texel *= 2;
    }
    const cv::Mat1f& t = levels_[std::size_t(level)];
    const int n = t.rows;
    const double x = u / texel - 0.5, y = v / texel - 0.5;
    const double fx = fastFloor(x), fy = fastFloor(y);
    const float ax = float(x - fx), ay = float(y - fy);
    const int x0 = int(int64_t(fx) & (n - 1)), y0 = int(int64_t(fy) & (n - 1));
    const int x1 = (x0 + 1) & (n - 1), y1 = (y0 + 1) & (n - 1);
    const float* r0 = t[y0];
    const float* r1 = t[y1];
    return (r0[x0] * (1 - ax) + r0[x1] * ax) * (1 - ay) + (r1[x0] * (1 - ax) + r1[x1] * ax) * ay;
  }

 private:
  double texel_;
  std::vector<cv::Mat1f> levels_;
};

// ---- the frame being drawn ---------------------------------------------------------

struct Camera {
  Intrinsics k;
  double height = 1.4, sp = 0, cp = 1;  // mount height, sin/cos pitch
  Pose2 ego;
  double sh = 0, ch = 1;  // sin/cos heading
  Vec3 position() const { return {ego.x, height, ego.z}; }
  // World (x right, y up, z forward) to camera (x right, y down, z forward).
  Vec3 toCamera(const Vec3& w) const {
    const double rx = w.x - ego.x, ry = w.y - height, rz = w.z - ego.z;
    const double xl = rx * ch - rz * sh, zl = rx * sh + rz * ch, yl = -ry;
    return {xl, yl * cp - zl * sp, yl * sp + zl * cp};
  }
  Vec3 dirToCamera(const Vec3& w) const {
    const double xl = w.x * ch - w.z * sh, zl = w.x * sh + w.z * ch, yl = -w.y;
    return {xl, yl * cp - zl * sp, yl * sp + zl * cp};
  }
};

struct Target {
  cv::Mat3b colour;
  cv::Mat1f depth;
  cv::Mat1w id;
  cv::Mat1w stamp;  // the last object that counted each pixel, so faces count once
  std::map<int, int> coverage;  // id -> pixels drawn, hidden or not
};

enum class Blend { Opaque, AlphaTest, Darken };

// A planar rectangle O + a E1 + b E2, a in [0, A], b in [0, B] (metres); the
// shader gets (a, b, metres per pixel) and returns a colour and an alpha.
struct Quad {
  Vec3 o, e1, e2;  // world; e1, e2 unit and orthogonal
  double a_len = 1, b_len = 1;
};

template <class Shader>
void drawQuad(Target& tg, const Camera& cam, const Quad& q, Shader&& shade, uint16_t id,
              Blend blend, cv::Rect2d* bounds = nullptr) {
  const int W = tg.colour.cols, H = tg.colour.rows;
  const Vec3 corners[4] = {q.o, q.o + q.e1 * q.a_len, q.o + q.e1 * q.a_len + q.e2 * q.b_len,
                           q.o + q.e2 * q.b_len};
  // Clip against the near plane in camera space.
  constexpr double kNear = 0.05;
  std::array<Vec3, 8> poly;
  int n = 0;
  Vec3 cc[4];
  for (int i = 0; i < 4; i++) cc[i] = cam.toCamera(corners[i]);
  for (int i = 0; i < 4; i++) {
    const Vec3 &a = cc[i], &b = cc[(i + 1) % 4];
    const bool ina = a.z >= kNear, inb = b.z >= kNear;
    if (ina) poly[std::size_t(n++)] = a;
    if (ina != inb) poly[std::size_t(n++)] = a + (b - a) * ((kNear - a.z) / (b.z - a.z));
  }
  if (n < 3) return;
  const Intrinsics& k = cam.k;
  double px[8], py[8];
  double ymin = 1e30, ymax = -1e30, xmin = 1e30, xmax = -1e30;
  for (int i = 0; i < n; i++) {
    px[i] = k.fx * poly[std::size_t(i)].x / poly[std::size_t(i)].z + k.cx;
    py[i] = k.fy * poly[std::size_t(i)].y / poly[std::size_t(i)].z + k.cy;
    ymin = std::min(ymin, py[i]);
    ymax = std::max(ymax, py[i]);
    xmin = std::min(xmin, px[i]);
    xmax = std::max(xmax, px[i]);
  }
  if (bounds) *bounds = cv::Rect2d(xmin, ymin, xmax - xmin, ymax - ymin);
  const int y0 = std::max(0, int(std::ceil(ymin))), y1 = std::min(H - 1, int(std::floor(ymax)));
  if (y0 > y1 || xmax < 0 || xmin > W - 1) return;

  // Plane in camera coordinates.
  const Vec3 O = cam.toCamera(q.o), E1 = cam.dirToCamera(q.e1), E2 = cam.dirToCamera(q.e2);
  const Vec3 N = cross(E1, E2);
  const double NO = dot(N, O), OE1 = dot(O, E1), OE2 = dot(O, E2);
  int& covered = tg.coverage[id];
  for (int y = y0; y <= y1; y++) {
    double xl = 1e30, xr = -1e30;
    for (int i = 0; i < n; i++) {
      const int j = (i + 1) % n;
      const double ya = py[i], yb = py[j];
      if ((y < std::min(ya, yb)) || (y > std::max(ya, yb))) continue;
      double x;
      if (std::abs(yb - ya) < 1e-12) {
        xl = std::min(xl, std::min(px[i], px[j]));
        xr = std::max(xr, std::max(px[i], px[j]));
        continue;
      }
      x = px[i] + (px[j] - px[i]) * (y - ya) / (yb - ya);
      xl = std::min(xl, x);
      xr = std::max(xr, x);
    }
    const int x0 = std::max(0, int(std::ceil(xl))), x1 = std::min(W - 1, int(std::floor(xr)));
    if (x0 > x1) continue;
    const double bv = (y - k.cy) / k.fy;
    // Along the row, N.d, E1.d and E2.d are linear in x.
    const double den0 = N.x * (x0 - k.cx) / k.fx + N.y * bv + N.z, dden = N.x / k.fx;
    const double e10 = E1.x * (x0 - k.cx) / k.fx + E1.y * bv + E1.z, de1 = E1.x / k.fx;
    const double e20 = E2.x * (x0 - k.cx) / k.fx + E2.y * bv + E2.z, de2 = E2.x / k.fx;
    const double inv_dlen = 1.0 / std::sqrt(((x0 - k.cx) / k.fx) * ((x0 - k.cx) / k.fx) + bv * bv + 1);
    const double inv_NO = 1.0 / NO;
    cv::Vec3b* crow = tg.colour.ptr<cv::Vec3b>(y);
    float* zrow = tg.depth.ptr<float>(y);
    uint16_t* irow = tg.id.ptr<uint16_t>(y);
    uint16_t* srow = tg.stamp.ptr<uint16_t>(y);
    // An object's own pixel, counted once however many of its faces cover it.
    auto count = [&](int x) {
      if (srow[x] != id) {
        srow[x] = id;
        covered++;
      }
    };
    for (int x = x0; x <= x1; x++) {
      const int i = x - x0;
      const double den = den0 + dden * i;
      if (std::abs(den) < 1e-12) continue;
      const double r = 1.0 / den;  // the one division of the pixel
      const double t = NO * r;
      if (t <= 0) continue;
      const double a = t * (e10 + de1 * i) - OE1;
      const double b = t * (e20 + de2 * i) - OE2;
      if (a < -1e-6 || b < -1e-6 || a > q.a_len + 1e-6 || b > q.b_len + 1e-6) continue;
      const bool hidden = float(t) >= zrow[x];
      // Hidden scenery costs no shading; objects count every pixel they cover
      // (for their occlusion), so sprites are shaded for their alpha.
      if (hidden && (id == 0 || blend != Blend::AlphaTest)) {
        if (id != 0) count(x);
        continue;
      }
      // Metres per pixel on the surface, larger at grazing angles; 1/t = den/NO.
      const double graze = std::max(0.15, std::abs(den) * inv_dlen);
      const double inv_foot = k.fx * graze * den * inv_NO;
      const Foot foot{1.0 / inv_foot, inv_foot};
      float alpha = 1.0f;
      const Bgr c = shade(a, b, foot, alpha);
      if (blend == Blend::AlphaTest && alpha < 0.5f) continue;
      if (id != 0) count(x);
      if (hidden) continue;
      if (blend == Blend::Darken) {
        const cv::Vec3b d = crow[x];
        const float m = 1.0f - alpha * (1.0f - c.b / 255.0f);
        crow[x] = cv::Vec3b(uchar(d[0] * m), uchar(d[1] * m), uchar(d[2] * m));
        continue;
      }
      crow[x] = toPixel(c);
      zrow[x] = float(t);
      irow[x] = id;
    }
  }
}

// Which id a pixel belongs to, for objects: index + 1 folded into 16 bits.
inline uint16_t objectId(int index) { return uint16_t(index % 65535 + 1); }

}  // namespace

// ---- the renderer ---------------------------------------------------------------------

struct Renderer::Impl {
  CameraSpec spec;
  RenderOptions options;
  uint64_t seed;
  Intrinsics k;
  CameraMount mount;
  NoiseTexture asphalt, concrete, grass, wall;
  std::vector<cv::Mat> crops;       // vehicle rear textures from a folder
  std::vector<cv::Mat4b> trees;     // tree sprites (BGRA)
  Target target;
  cv::Mat previous;                 // for motion blur
  cv::Mat noise;                    // a bank of sensor noise
  long long frames = 0;

  Impl(const CameraSpec& s, int width, int height, uint64_t sd, const RenderOptions& o)
      : spec(s),
        options(o),
        seed(sd),
        asphalt(sd ^ 1, 256, 0.02, {{0.6, 1.0}, {1.5, 0.8}, {4.0, 0.6}, {12.0, 0.5}}),
        concrete(sd ^ 2, 256, 0.02, {{0.8, 0.6}, {6.0, 0.8}}),
        grass(sd ^ 3, 256, 0.03, {{0.7, 1.0}, {4.0, 0.8}, {20.0, 0.5}}),
        wall(sd ^ 4, 256, 0.02, {{0.8, 0.5}, {5.0, 0.5}, {30.0, 0.4}}) {
    k = Intrinsics::fromHorizontalFov(width, height, s.hfov_deg);
    mount.height = s.mount_height;
    mount.pitch = s.pitch_deg * M_PI / 180.0;
    makeTrees();
    if (!o.texture_folder.empty()) loadCrops(o.texture_folder);
    target.colour.create(height, width);
    target.depth.create(height, width);
    target.id.create(height, width);
    target.stamp.create(height, width);
  }

  // `source`: a folder searched recursively, or a text file listing images one
  // per line (relative paths from the list's folder).
  void loadCrops(const std::string& source) {
    namespace fs = std::filesystem;
    std::vector<std::string> files;
    std::error_code ec;
    if (fs::is_regular_file(source, ec)) {
      std::ifstream list(source);
      const fs::path base = fs::path(source).parent_path();
      for (std::string line; std::getline(list, line);) {
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        const fs::path p(line);
        files.push_back(p.is_absolute() ? line : (base / p).string());
      }
    } else {
      for (const auto& e : fs::recursive_directory_iterator(source, ec)) {
        const std::string ext = e.path().extension().string();
        if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
          files.push_back(e.path().string());
      }
      std::sort(files.begin(), files.end());  // the same order on every machine
    }
    for (const std::string& f : files) {
      cv::Mat img = cv::imread(f, cv::IMREAD_COLOR);
      if (!img.empty()) crops.push_back(img);
    }
  }

  void makeTrees() {
    cv::RNG rng(seed ^ 0x7733);
    for (int v = 0; v < 4; v++) {
      cv::Mat4b t(256, 128, cv::Vec4b(0, 0, 0, 0));
      // Trunk.
      const cv::Scalar bark(40 + rng.uniform(0, 20), 60 + rng.uniform(0, 20), 80 + rng.uniform(0, 20), 255);
      cv::rectangle(t, cv::Point(58, 150), cv::Point(69, 255), bark, cv::FILLED);
      // Crown: overlapping blobs of leaf colours.
      for (int i = 0; i < 90; i++) {
        const double ang = rng.uniform(0.0, 2 * M_PI), r = std::sqrt(rng.uniform(0.0, 1.0)) * 46;
        const cv::Point c(int(64 + r * std::cos(ang)), int(88 + r * std::sin(ang) * 1.25));
        const int g = 70 + rng.uniform(0, 80);
        cv::circle(t, c, 8 + rng.uniform(0, 10),
                   cv::Scalar(20 + rng.uniform(0, 30), g, 25 + rng.uniform(0, 40), 255), cv::FILLED,
                   cv::LINE_8);
      }
      trees.push_back(t);
    }
  }

  Camera camera(const FrameState& f) const {
    Camera c;
    c.k = k;
    c.height = mount.height;
    c.sp = std::sin(mount.pitch);
    c.cp = std::cos(mount.pitch);
    c.ego = f.ego.pose;
    c.sh = std::sin(c.ego.heading);
    c.ch = std::cos(c.ego.heading);
    return c;
  }

  // ---- sky and ground ----

  void drawSky(const Camera& cam) {
    const int H = target.colour.rows;
    const double horizon = k.cy - k.fy * std::tan(mount.pitch);
    const Bgr top{200, 150, 95}, low{235, 215, 200};
    for (int y = 0; y < H; y++) {
      const double t = clamp01((horizon - y) / (0.8 * H));
      const cv::Vec3b c = toPixel(mix(low, top, std::sqrt(t)));
      target.colour.row(y).setTo(c);
    }
    target.depth.setTo(std::numeric_limits<float>::infinity());
    target.id.setTo(0);
    target.stamp.setTo(0);
    (void)cam;
  }

  Bgr groundColour(const RoadSpec& road, double s, double d, Foot foot_s, Foot foot_d, Foot foot) const {
    const double left = -road.oncoming_lanes * road.lane_width;
    const double right = road.lanes * road.lane_width;
    const double kerb = 0.2;
    const double side = road.sidewalk_width;
    const double out = d < left ? left - d : d > right ? d - right : 0;
    if (out <= 0) {
      // Carriageway, with its markings where a line is near: edge lines, the
      // centre line (double yellow), dashed lane lines.
      // Asphalt: grain and aggregate, with the contrast real roads show a camera.
      const float n = asphalt.sample(s, d, foot);
      Bgr c{float(92 + 16 * n), float(94 + 16 * n), float(96 + 16 * n)};
      const double reach = 0.25 + foot_d.m;
      double white = 0, yellow = 0;
      if (d - left < 0.3 + reach) white += coverage(d, left + 0.15, left + 0.3, foot_d);
      if (right - d < 0.3 + reach) white += coverage(d, right - 0.3, right - 0.15, foot_d);
      const double w = road.lane_width;
      const int line = int(fastFloor(d / w + 0.5));  // the lane boundary closest to d
      const double nearest = line * w;
      if (std::abs(d - nearest) < reach) {
        if (line == 0 && road.oncoming_lanes > 0) {
          yellow = coverage(d, -0.2, -0.07, foot_d) + coverage(d, 0.07, 0.2, foot_d);
        } else if ((line > 0 && line < road.lanes) || (line < 0 && -line < road.oncoming_lanes)) {
          white += coverage(d, nearest - 0.075, nearest + 0.075, foot_d) * periodic(s, 9.0, 0.0, 3.0, foot_s);
        }
      }
      if (white > 0) c = mix(c, Bgr{225, 228, 230}, clamp01(white));
      if (yellow > 0) c = mix(c, Bgr{40, 170, 215}, clamp01(yellow));
      return c;
    }
    // Outside the carriageway: kerb stones, sidewalk, verge.
    if (out < kerb + side) {
      const float m = concrete.sample(s, d, foot);
      if (out < kerb) return Bgr{float(170 + 10 * m), float(172 + 10 * m), float(175 + 10 * m)};
      const double joints = std::max(periodic(s, 1.0, 0.0, 0.03, foot_s), periodic(out, 1.5, 0.0, 0.03, foot_d));
      Bgr p{float(150 + 12 * m), float(155 + 12 * m), float(160 + 12 * m)};
      return mix(p, Bgr{100, 104, 108}, clamp01(joints));
    }
    const float gn = grass.sample(s, d, foot);
    return Bgr{float(45 + 10 * gn), float(95 + 22 * gn), float(80 + 14 * gn)};
  }

  void drawGround(const Camera& cam, const Road& road, double ego_s) {
    const int W = target.colour.cols, H = target.colour.rows;
    const RoadSpec& rs = road.spec();
    constexpr int kStep = 16;  // exact road coordinates every kStep pixels, linear between
    std::vector<double> ss(std::size_t(W / kStep + 2)), dd(ss.size());
    for (int y = 0; y < H; y++) {
      const double b = (y - k.cy) / k.fy;
      const double yl = b * cam.cp + cam.sp, zl = -b * cam.sp + cam.cp;
      if (yl <= 1e-4) continue;
      const double t = cam.height / yl;  // camera depth of this row's ground
      if (t > 400) continue;             // beyond the far plane: sky shows
      const double Z = t * zl;
      const Foot foot_d = Foot::of(t / k.fx);
      const Foot foot_s = Foot::of(cam.height / (yl * yl * k.fy));
      const Foot foot = foot_d.m > foot_s.m ? foot_d : foot_s;
      // World point of pixel x: linear in x.
      auto world = [&](double x, double& wx, double& wz) {
        const double X = t * (x - k.cx) / k.fx;
        wx = cam.ego.x + X * cam.ch + Z * cam.sh;
        wz = cam.ego.z - X * cam.sh + Z * cam.ch;
      };
      const int nsamp = W / kStep + 2;
      for (int i = 0; i < nsamp; i++) {
        double wx, wz;
        world(std::min(double(i * kStep), double(W - 1 + kStep)), wx, wz);
        road.project(wx, wz, ego_s + Z, 60 + 1.5 * Z, ss[std::size_t(i)], dd[std::size_t(i)]);
      }
      cv::Vec3b* crow = target.colour.ptr<cv::Vec3b>(y);
      float* zrow = target.depth.ptr<float>(y);
      const float tz = float(t);
      const double fog = clamp01((t - 120.0) / 280.0);
      const Bgr haze{235, 215, 200};
      for (int x = 0; x < W; x++) {
        if (zrow[x] <= tz) continue;  // something stands in front
        const int i = x / kStep;
        const double a = double(x - i * kStep) / kStep;
        const double s = ss[std::size_t(i)] + (ss[std::size_t(i + 1)] - ss[std::size_t(i)]) * a;
        const double d = dd[std::size_t(i)] + (dd[std::size_t(i + 1)] - dd[std::size_t(i)]) * a;
        Bgr c = groundColour(rs, s, d, foot_s, foot_d, foot);
        if (fog > 0) c = mix(c, haze, fog);
        crow[x] = toPixel(c);
        zrow[x] = tz;
      }
    }
  }

  // ---- scenery ----

  // Facades and trees along both sides, from fixed 16 m (buildings) and 12 m
  // (trees) slots along the road so that they never move between frames.
  void drawScenery(const Camera& cam, const Road& road, double ego_s) {
    const RoadSpec& rs = road.spec();
    const double left = -rs.oncoming_lanes * rs.lane_width - 0.2 - rs.sidewalk_width;
    const double right = rs.lanes * rs.lane_width + 0.2 + rs.sidewalk_width;
    // Slot i of `len` metres on each side (0 right, 1 left) within view;
    // `out` is the sidewalk's outer edge, `sign` points away from the road.
    auto slots = [&](double len, auto&& fn) {
      for (int side = 0; side < 2; side++)
        for (int64_t i = int64_t(std::floor((ego_s - 30) / len)); i * len < ego_s + 260; i++)
          fn(i, side, side == 0 ? 1.0 : -1.0, side == 0 ? right : left);
    };
    if (rs.buildings)
      slots(16.0, [&](int64_t i, int side, double sign, double out) {
        if (hashUnit(seed, i, side, 1) < 0.1) return;  // an empty lot
        const double gap = 0.5 + 3.5 * hashUnit(seed, i, side, 2);
        const double height = 5.0 + 18.0 * std::pow(hashUnit(seed, i, side, 3), 1.5);
        const double setback = rs.building_setback + 3.0 * hashUnit(seed, i, side, 4);
        drawBuilding(cam, road, i, side, i * 16.0 + gap * 0.5, (i + 1) * 16.0 - gap * 0.5,
                     out + sign * setback, sign, height);
      });
    if (rs.trees)
      slots(12.0, [&](int64_t i, int side, double sign, double out) {
        if (hashUnit(seed, i, side, 11) < 0.35) return;
        const double s = (i + 0.2 + 0.6 * hashUnit(seed, i, side, 12)) * 12.0;
        const double h = 4.5 + 4.0 * hashUnit(seed, i, side, 13);
        drawBillboard(cam, road.at(s, out - sign * 0.6), h * 0.55, h, 0.0,
                      trees[std::size_t(hashUnit(seed, i, side, 14) * 4) % 4], 0, nullptr);
      });
  }

  void drawBuilding(const Camera& cam, const Road& road, int64_t slot, int side, double s0, double s1,
                    double dface, double sign, double height) {
    const Bgr base = fromRgb(std::array<uint32_t, 8>{0xb8a48c, 0x9c9a94, 0xc8c0b0, 0x8c6c5c, 0xa8b0b8,
                                                     0xd0c8b8, 0x706860, 0xb09070}[std::size_t(hashUnit(seed, slot, side, 5) * 8)]);
    const double bay = 2.6 + 1.2 * hashUnit(seed, slot, side, 6);
    const double win_w = bay * (0.45 + 0.2 * hashUnit(seed, slot, side, 7));
    const double floor_h = 3.0 + 0.4 * hashUnit(seed, slot, side, 8);
    const Bgr glass = fromRgb(hashUnit(seed, slot, side, 9) < 0.5 ? 0x36485a : 0x4a5866);
    const double win_lo = 0.5 * (bay - win_w), win_hi = 0.5 * (bay + win_w);
    const Period bays(bay), floors(floor_h);
    const double glass_top = 0.9 + floor_h * 0.5;
    const Bgr plinth = scale(base, 0.6), sill_c = scale(base, 0.7), sky_glint{200, 190, 180};
    auto facade = [&](double a_off) {
      return [=, this](double a, double b, Foot foot, float&) {
        const double aa = a + a_off;
        const float n = wall.sample(aa, b, foot);
        if (b <= 0.6) return scale(plinth, 1.0 + 0.08 * n);
        Bgr c = scale(base, 0.9 + 0.06 * n);
        // Windows in a grid of bays and floors, each with a sill below it;
        // the horizontal pattern is only worked out on rows that have glass.
        const double vw = periodic(b, floors, 0.9, glass_top, foot);
        const double vs = periodic(b, floors, 0.75, 0.9, foot);
        if (vw <= 0 && vs <= 0) return c;
        if (vs > 0) c = mix(c, sill_c, clamp01(vs * periodic(aa, bays, win_lo - 0.1, win_hi + 0.1, foot)));
        if (vw > 0) {
          const double win = vw * periodic(aa, bays, win_lo, win_hi, foot);
          if (win > 0) c = mix(c, mix(glass, sky_glint, clamp01(0.01 * b + 0.05 * n)), clamp01(win));
        }
        return c;
      };
    };
    // The facade as chords of at most 8 m, so that it follows curves.
    const int pieces = std::max(1, int(std::ceil((s1 - s0) / 8.0)));
    double a_off = 0;
    for (int p = 0; p < pieces; p++) {
      const double sa = s0 + (s1 - s0) * p / pieces, sb = s0 + (s1 - s0) * (p + 1) / pieces;
      const Pose2 A = road.at(sa, dface), B = road.at(sb, dface);
      Quad q;
      q.o = {A.x, 0, A.z};
      const Vec3 e{B.x - A.x, 0, B.z - A.z};
      q.a_len = std::sqrt(dot(e, e));
      if (q.a_len < 1e-6) continue;
      q.e1 = e * (1.0 / q.a_len);
      q.e2 = {0, 1, 0};
      q.b_len = height;
      drawQuad(target, cam, q, facade(a_off), 0, Blend::Opaque);
      a_off += q.a_len;
    }
    // Side walls, seen through the gaps between buildings: only the one
    // facing the camera, and only as deep as a gap lets one see.
    const Vec3 eye = cam.position();
    for (double se : {s0, s1}) {
      const Pose2 A = road.at(se, dface), B = road.at(se, dface + sign * 6.0);
      Quad q;
      q.o = {A.x, 0, A.z};
      const Vec3 e{B.x - A.x, 0, B.z - A.z};
      q.a_len = std::sqrt(dot(e, e));
      q.e1 = e * (1.0 / q.a_len);
      q.e2 = {0, 1, 0};
      q.b_len = height;
      const Vec3 outward = se == s0 ? Vec3{-std::sin(A.heading), 0, -std::cos(A.heading)}
                                    : Vec3{std::sin(A.heading), 0, std::cos(A.heading)};
      if (dot(outward, eye - q.o) <= 0) continue;
      drawQuad(target, cam, q, [&](double a, double b, Foot foot, float&) {
        return scale(base, 0.7 + 0.05 * wall.sample(a, b, foot));
      }, 0, Blend::Opaque);
    }
  }

  // ---- actors ----

  void drawShadow(const Camera& cam, const ObjectState& o) {
    const double sh = std::sin(o.pose.heading), ch = std::cos(o.pose.heading);
    const Vec3 fwd{sh, 0, ch}, rgt{ch, 0, -sh};
    const double L = o.length + 0.4, W = o.width + 0.3;
    Quad q;
    q.o = Vec3{o.pose.x, 0.005, o.pose.z} - fwd * (0.5 * L) - rgt * (0.5 * W);
    q.e1 = rgt;
    q.e2 = fwd;
    q.a_len = W;
    q.b_len = L;
    drawQuad(target, cam, q, [&](double a, double b, Foot, float& alpha) {
      const double u = 2 * a / W - 1, v = 2 * b / L - 1;
      alpha = float(0.65 * clamp01(1.6 * (1 - std::max(u * u, v * v))));
      return Bgr{0, 0, 0};
    }, 0, Blend::Darken);
  }

  // A box of the object's footprint from height y0 to y1, inset by `inset` on
  // each side and shifted `shift` metres back; faces turned away are skipped.
  template <class FaceShader>
  void drawBox(const Camera& cam, const ObjectState& o, double L, double W, double y0, double y1,
               double shift, uint16_t id, FaceShader&& shader, cv::Rect2d* bounds) {
    const double sh = std::sin(o.pose.heading), ch = std::cos(o.pose.heading);
    const Vec3 fwd{sh, 0, ch}, rgt{ch, 0, -sh}, up{0, 1, 0};
    const Vec3 c = Vec3{o.pose.x, 0, o.pose.z} - fwd * shift;
    const Vec3 eye = cam.position();
    struct Face {
      Vec3 o, e1, e2;
      double a, b;
      int kind;  // 0 rear, 1 front, 2 left, 3 right, 4 top
      Vec3 normal;
    };
    const double H = y1 - y0;
    const Vec3 rl = c - fwd * (0.5 * L) - rgt * (0.5 * W) + up * y0;  // rear-left-bottom
    const Face faces[5] = {
        {rl, rgt, up, W, H, 0, fwd * -1.0},
        {rl + fwd * L + rgt * W, rgt * -1.0, up, W, H, 1, fwd},
        {rl + fwd * L, fwd * -1.0, up, L, H, 2, rgt * -1.0},
        {rl + rgt * W, fwd, up, L, H, 3, rgt},
        {rl + up * H, rgt, fwd, W, L, 4, up},
    };
    for (const Face& f : faces) {
      const Vec3 centre = f.o + f.e1 * (0.5 * f.a) + f.e2 * (0.5 * f.b);
      if (dot(f.normal, eye - centre) <= 0) continue;
      Quad q{f.o, f.e1, f.e2, f.a, f.b};
      cv::Rect2d r;
      drawQuad(target, cam, q, [&](double a, double b, Foot foot, float& alpha) {
        return shader(f.kind, a / f.a, b / f.b, foot, alpha);
      }, id, Blend::Opaque, &r);
      if (bounds && r.width > 0) *bounds = bounds->width > 0 ? (*bounds | r) : r;
    }
  }

  void drawVehicle(const Camera& cam, const ObjectState& o, cv::Rect2d* bounds) {
    const uint16_t id = objectId(o.index);
    const Bgr body = fromRgb(o.colour);
    const Bgr dark{30, 30, 32}, glassc{70, 55, 45};
    const bool car = o.kind == ActorKind::Car;
    const cv::Mat* crop = nullptr;
    if (!crops.empty()) {
      // The scenario's choice, or one drawn for this vehicle for its whole life.
      const std::size_t pick = o.texture >= 0 ? std::size_t(o.texture)
                                              : std::size_t(hashUnit(seed, o.index, 77) * double(crops.size()));
      crop = &crops[pick % crops.size()];
    }
    const double body_top = car && !crop ? 0.58 * o.height : o.height;
    // Lower body (or the whole of a bus, a truck, or a vehicle with a photo rear).
    auto body_shader = [&](int kind, double u, double v, Foot foot, float&) -> Bgr {
      if (crop && kind == 0) {
        // Bilinear: the photos are small (64x64) and seen large up close.
        // The photos show some road below the car; that strip is left out so
        // that the wheels in the photo touch the road, not float above it.
        const double x = std::clamp(u * crop->cols - 0.5, 0.0, crop->cols - 1.0);
        const double y = std::clamp((1 - v) * (1 - kCropRoadMargin) * crop->rows - 0.5, 0.0, crop->rows - 1.0);
        const int x0 = int(x), y0 = int(y);
        const int x1 = std::min(x0 + 1, crop->cols - 1), y1 = std::min(y0 + 1, crop->rows - 1);
        const float ax = float(x - x0), ay = float(y - y0);
        const cv::Vec3b &p00 = crop->at<cv::Vec3b>(y0, x0), &p01 = crop->at<cv::Vec3b>(y0, x1);
        const cv::Vec3b &p10 = crop->at<cv::Vec3b>(y1, x0), &p11 = crop->at<cv::Vec3b>(y1, x1);
        Bgr c;
        float* out[3] = {&c.b, &c.g, &c.r};
        for (int ch = 0; ch < 3; ch++)
          *out[ch] = (p00[ch] * (1 - ax) + p01[ch] * ax) * (1 - ay) + (p10[ch] * (1 - ax) + p11[ch] * ax) * ay;
        return c;
      }
      const Foot fu = foot.in(std::max(o.width, 0.5)), fv = foot.in(std::max(body_top, 0.5));
      Bgr c = scale(body, 0.92 + 0.08 * v);
      if (kind == 4) return scale(body, 1.05);
      if (kind == 0 || kind == 1) {
        // Bumper, lights (red at the rear, white at the front), plate.
        c = mix(c, dark, coverage(v, 0.0, car ? 0.22 : 0.12, fv));
        const Bgr light = kind == 0 ? Bgr{40, 30, 200} : Bgr{215, 225, 230};
        const double lv = car ? coverage(v, 0.55, 0.85, fv) : coverage(v, 0.15, 0.3, fv);
        c = mix(c, light, lv * (coverage(u, 0.03, 0.2, fu) + coverage(u, 0.8, 0.97, fu)));
        c = mix(c, Bgr{235, 235, 235}, coverage(u, 0.38, 0.62, fu) * coverage(v, 0.28, 0.48, fv));
        if (!car) {
          // Buses and trucks: a big rear window or doors.
          c = mix(c, glassc, coverage(u, 0.1, 0.9, fu) * coverage(v, 0.55, 0.9, fv) * (o.kind == ActorKind::Bus ? 1.0 : 0.0));
          c = mix(c, scale(body, 0.75), periodic(u, 0.5, 0.49, 0.51, fu) * coverage(v, 0.35, 0.95, fv) * (o.kind == ActorKind::Truck ? 1.0 : 0.0));
        }
      } else {
        // Sides: wheels, a dark sill, windows along a bus.
        const double L = o.length;
        const Foot fl = foot.in(L);
        const double wheel_r = 0.33 / body_top;
        for (double wu : {0.18, 0.82}) {
          const double du = (u - wu) * L / body_top, dv = v - wheel_r;
          const double r = std::sqrt(du * du + dv * dv);
          c = mix(c, Bgr{22, 22, 24}, clamp01((wheel_r - r) * fv.inv + 0.5));
        }
        c = mix(c, dark, coverage(v, 0.0, 0.08, fv));
        if (o.kind == ActorKind::Bus)
          c = mix(c, glassc, coverage(v, 0.55, 0.88, fv) * periodic(u, 0.1, 0.01, 0.09, fl));
      }
      return c;
    };
    drawBox(cam, o, o.length, o.width, 0.0, body_top, 0.0, id, body_shader, bounds);
    if (car && !crop) {
      // The cabin: narrower, shorter, set back, mostly glass.
      auto cabin_shader = [&](int kind, double u, double v, Foot foot, float&) -> Bgr {
        if (kind == 4) return scale(body, 1.05);
        const Foot fu = foot.in(std::max(0.86 * o.width, 0.5)), fv = foot.in(std::max(0.42 * o.height, 0.3));
        const double glass = coverage(u, 0.08, 0.92, fu) * coverage(v, 0.08, 0.9, fv);
        return mix(scale(body, 0.95), glassc, glass);
      };
      drawBox(cam, o, 0.52 * o.length, 0.86 * o.width, body_top, o.height, 0.08 * o.length, id,
              cabin_shader, bounds);
    }
  }

  // A walking person drawn at the size it will be seen, as a camera-facing sprite.
  void drawPedestrian(const Camera& cam, const ObjectState& o, cv::Rect2d* bounds) {
    const double range = std::hypot(o.pose.x - cam.ego.x, o.pose.z - cam.ego.z);
    const double px_h = k.fy * o.height / std::max(range, 0.5);
    const int sh = std::clamp(int(px_h * 1.1) + 8, 24, 1024);
    const int sw = std::max(12, sh / 2);
    cv::Mat4b sprite(sh, sw, cv::Vec4b(0, 0, 0, 0));
    // Clothes and skin from the object's index, steady over its life.
    const uint64_t hs = uint64_t(o.index) * 7919 + seed;
    auto pick = [&](int salt, std::initializer_list<uint32_t> c) {
      return *(c.begin() + std::size_t(hashUnit(hs, salt) * double(c.size())) % c.size());
    };
    auto colour = [](uint32_t rgb) {
      return cv::Scalar(rgb & 255, (rgb >> 8) & 255, (rgb >> 16) & 255, 255);
    };
    const cv::Scalar skin = colour(pick(1, {0xe0b090, 0xc89070, 0x8d5a3c, 0x5a3a28, 0xf0c8a8}));
    const cv::Scalar shirt = colour(pick(2, {0x2050a0, 0xa02020, 0x303030, 0xe0e0e0, 0x208040, 0xd0a020, 0x604080}));
    const cv::Scalar trousers = colour(pick(3, {0x202840, 0x303030, 0x50483c, 0x284060, 0x706860}));
    const cv::Scalar hair = colour(pick(4, {0x201810, 0x503020, 0x101010, 0x806040}));
    // Body proportions in sprite pixels; the feet touch the bottom margin.
    const double H = sh / 1.1, top = sh - 4 - H;
    auto P = [&](double fx, double fy) { return cv::Point2d(sw * 0.5 + fx * H, top + fy * H); };
    // How much of the gait shows: legs scissor when seen from the side.
    const double vx = o.pose.x - cam.ego.x, vz = o.pose.z - cam.ego.z;
    const double view = std::atan2(vx, vz);
    const double side = std::abs(std::sin(o.pose.heading - view));
    const double moving = o.speed > 0.05 ? 1.0 : 0.0;
    const double swing = 0.45 * moving * (0.35 + 0.65 * side) * std::sin(o.walk_phase);
    const int lw = std::max(2, int(H * 0.075));  // limb thickness
    auto limb = [&](cv::Point2d a, double len, double ang, const cv::Scalar& c, int width) {
      const cv::Point2d b = a + cv::Point2d(std::sin(ang) * len, std::cos(ang) * len);
      cv::line(sprite, cv::Point(a * 16), cv::Point(b * 16), c, width, cv::LINE_AA, 4);
      return b;
    };
    const cv::Point2d hip = P(0, 0.53), shoulder_l = P(-0.1, 0.19), shoulder_r = P(0.1, 0.19);
    // Legs: thigh and shin, the knee bending on the back swing.
    for (int leg = 0; leg < 2; leg++) {
      const double a = (leg ? 1 : -1) * swing;
      const cv::Point2d h = hip + cv::Point2d((leg ? 0.045 : -0.045) * H, 0);
      const cv::Point2d knee = limb(h, 0.245 * H, a, trousers, lw + 2);
      const cv::Point2d foot = limb(knee, 0.235 * H, a - (a < 0 ? 0.5 * a : 0.0), trousers, lw + 1);
      cv::ellipse(sprite, cv::Point(foot * 16), cv::Size(int(0.04 * H * 16), int(0.018 * H * 16)), 0, 0, 360,
                  cv::Scalar(25, 25, 25, 255), cv::FILLED, cv::LINE_AA, 4);
    }
    // Torso: a trapezoid from the shoulders to the hips.
    const std::vector<cv::Point> torso = {cv::Point(P(-0.12, 0.18) * 16), cv::Point(P(0.12, 0.18) * 16),
                                          cv::Point(P(0.09, 0.54) * 16), cv::Point(P(-0.09, 0.54) * 16)};
    cv::fillConvexPoly(sprite, torso, shirt, cv::LINE_AA, 4);
    // Arms swing against the legs.
    for (int arm = 0; arm < 2; arm++) {
      const double a = (arm ? -1 : 1) * swing * 0.8;
      const cv::Point2d elbow = limb(arm ? shoulder_r : shoulder_l, 0.17 * H, a + (arm ? -0.08 : 0.08), shirt, lw);
      const cv::Point2d hand = limb(elbow, 0.16 * H, a * 1.2 + (arm ? -0.04 : 0.04), skin, std::max(2, lw - 1));
      cv::circle(sprite, cv::Point(hand * 16), int(0.025 * H * 16), skin, cv::FILLED, cv::LINE_AA, 4);
    }
    // Neck and head.
    limb(P(0, 0.15), 0.04 * H, 0, skin, lw);
    cv::ellipse(sprite, cv::Point(P(0, 0.075) * 16), cv::Size(int(0.055 * H * 16), int(0.07 * H * 16)), 0, 0, 360,
                skin, cv::FILLED, cv::LINE_AA, 4);
    cv::ellipse(sprite, cv::Point(P(0, 0.055) * 16), cv::Size(int(0.058 * H * 16), int(0.055 * H * 16)), 0, 180,
                360, hair, cv::FILLED, cv::LINE_AA, 4);
    // Anti-aliased edges: make alpha binary so that depth and the id buffer agree.
    for (int y = 0; y < sh; y++)
      for (int x = 0; x < sw; x++) {
        cv::Vec4b& p = sprite(y, x);
        p[3] = p[3] >= 128 ? 255 : 0;
      }
    // Round bodies, lit from above: each horizontal run of the figure is
    // shaded as a cylinder, and the light falls off towards the feet. Real
    // clothes have these gradients inside the outline, which is what
    // gradient-based detectors (HOG) see of a person besides the outline.
    for (int y = 0; y < sh; y++) {
      const double light = 1.05 - 0.25 * std::clamp((y - top) / H, 0.0, 1.0);
      cv::Vec4b* row = sprite.ptr<cv::Vec4b>(y);
      for (int x = 0; x < sw;) {
        if (!row[x][3]) {
          x++;
          continue;
        }
        int end = x;
        while (end < sw && row[end][3]) end++;
        const double n = end - x;
        for (int i = x; i < end; i++) {
          const double t = (i - x + 0.5) / n;  // 0..1 across the run
          const double f = light * (0.62 + 0.45 * std::sin(M_PI * std::pow(t, 0.8)));
          for (int ch = 0; ch < 3; ch++) row[i][ch] = cv::saturate_cast<uint8_t>(row[i][ch] * f);
        }
        x = end;
      }
    }
    const double w_m = o.height * sw / H, h_m = o.height * sh / H;
    // The sprite's bottom margin is below the feet: sink it so the feet touch the road.
    Pose2 at = o.pose;
    const uint16_t id = objectId(o.index);
    drawBillboard(cam, at, w_m, h_m, (sh - (top + H)) / H * o.height, sprite, id, bounds);
  }

  // A camera-facing vertical sprite standing at `at`, `w` x `h` metres, its
  // bottom `sink` metres below the road; `bounds` gets the projection of its
  // opaque texels (the object's true extent), when asked for.
  void drawBillboard(const Camera& cam, const Pose2& at, double w, double h, double sink,
                     const cv::Mat4b& sprite, uint16_t id, cv::Rect2d* bounds) {
    const double vx = at.x - cam.ego.x, vz = at.z - cam.ego.z;
    const double len = std::hypot(vx, vz);
    if (len < 0.3) return;
    const Vec3 e1{vz / len, 0, -vx / len};
    Quad q;
    q.o = Vec3{at.x, -sink, at.z} - e1 * (0.5 * w);
    q.e1 = e1;
    q.e2 = {0, 1, 0};
    q.a_len = w;
    q.b_len = h;
    const int sw = sprite.cols, sh = sprite.rows;
    drawQuad(target, cam, q, [&](double a, double b, Foot, float& alpha) {
      const int px = std::clamp(int(a / w * sw), 0, sw - 1);
      const int py = std::clamp(int((1.0 - b / h) * sh), 0, sh - 1);
      const cv::Vec4b p = sprite(py, px);
      alpha = p[3] / 255.0f;
      return Bgr{float(p[0]), float(p[1]), float(p[2])};
    }, id, Blend::AlphaTest);
    if (bounds) {
      // The silhouette's extent inside the sprite gives the object's true box:
      // project its corner texels (their outer edges).
      int x0 = sw, x1 = -1, y0 = sh, y1 = -1;
      for (int y = 0; y < sh; y++)
        for (int x = 0; x < sw; x++)
          if (sprite(y, x)[3]) {
            x0 = std::min(x0, x);
            x1 = std::max(x1, x);
            y0 = std::min(y0, y);
            y1 = std::max(y1, y);
          }
      if (x1 < 0) return;
      double xmin = 1e30, xmax = -1e30, ymin = 1e30, ymax = -1e30;
      for (double sx : {double(x0), double(x1 + 1)})
        for (double sy : {double(y0), double(y1 + 1)}) {
          const Vec3 w3 = q.o + q.e1 * (sx / sw * w) + q.e2 * ((1.0 - sy / sh) * h);
          const Vec3 c = cam.toCamera(w3);
          if (c.z <= 0.05) continue;
          const double u = k.fx * c.x / c.z + k.cx, v = k.fy * c.y / c.z + k.cy;
          xmin = std::min(xmin, u);
          xmax = std::max(xmax, u);
          ymin = std::min(ymin, v);
          ymax = std::max(ymax, v);
        }
      if (xmax >= xmin) *bounds = cv::Rect2d(xmin, ymin, xmax - xmin, ymax - ymin);
    }
  }

  void postProcess(const FrameState& f, cv::Mat& out) {
    if (options.exposure_wobble > 0) {
      const double gain = 1.0 + options.exposure_wobble * std::sin(2 * M_PI * f.t / 7.0) *
                                    std::sin(2 * M_PI * f.t / 2.3 + 1.0);
      out.convertTo(out, -1, gain, 0);
    }
    if (options.motion_blur && !previous.empty() && previous.size() == out.size()) {
      const double w = std::min(0.5, f.ego.speed / 40.0);
      cv::addWeighted(out, 1.0 - w, previous, w, 0, out);
    }
    if (options.motion_blur) out.copyTo(previous);
    if (options.noise_sigma > 0) {
      if (noise.empty() || noise.rows != out.rows + 64 || noise.cols != out.cols * 3 + 64) {
        noise.create(out.rows + 64, out.cols * 3 + 64, CV_16SC1);
        cv::RNG rng(seed ^ 0xabcdef);
        rng.fill(noise, cv::RNG::NORMAL, 0, options.noise_sigma);
      }
      // A different window of the bank each frame: cheap and deterministic.
      const int ox = int(hashUnit(seed, f.index, 1) * 64), oy = int(hashUnit(seed, f.index, 2) * 64);
      cv::Mat view = noise(cv::Rect(ox, oy, out.cols * 3, out.rows));
      cv::Mat flat = out.reshape(1), wide;
      flat.convertTo(wide, CV_16S);
      cv::add(wide, view, wide);
      wide.convertTo(flat, CV_8U);
    }
  }
};

Renderer::Renderer(const CameraSpec& spec, int width, int height, uint64_t seed, const RenderOptions& options)
    : impl_(std::make_unique<Impl>(spec, width, height, seed, options)) {}

Renderer::~Renderer() = default;

const Intrinsics& Renderer::intrinsics() const { return impl_->k; }
const CameraMount& Renderer::mount() const { return impl_->mount; }
const cv::Mat& Renderer::idBuffer() const { return impl_->target.id; }
int Renderer::textureCount() const { return int(impl_->crops.size()); }

void Renderer::render(const FrameState& frame, const Road& road, cv::Mat& bgr, std::vector<ObjectView>* views) {
  Impl& m = *impl_;
  Target& tg = m.target;
  tg.coverage.clear();
  const Camera cam = m.camera(frame);
  // Near to far, so that the depth test spares the shading of what is hidden:
  // actors, then scenery, then the ground where nothing stands, then the
  // shadows on it.
  m.drawSky(cam);
  std::vector<const ObjectState*> order;
  for (const ObjectState& o : frame.objects) order.push_back(&o);
  auto range = [&](const ObjectState* o) { return std::hypot(o->pose.x - cam.ego.x, o->pose.z - cam.ego.z); };
  std::sort(order.begin(), order.end(), [&](auto* a, auto* b) { return range(a) < range(b); });
  std::map<int, cv::Rect2d> bounds;
  std::vector<const ObjectState*> drawn;
  for (const ObjectState* o : order) {
    const Vec3 c = cam.toCamera({o->pose.x, 0.5 * o->height, o->pose.z});
    if (c.z < -std::max(o->length, 1.0) || range(o) > 300) continue;
    cv::Rect2d b;
    if (o->kind == ActorKind::Pedestrian) m.drawPedestrian(cam, *o, &b);
    else m.drawVehicle(cam, *o, &b);
    if (b.width > 0) bounds[o->index] = b;
    drawn.push_back(o);
  }
  m.drawScenery(cam, road, frame.ego.s);
  m.drawGround(cam, road, frame.ego.s);
  for (const ObjectState* o : drawn)
    if (o->kind != ActorKind::Pedestrian) m.drawShadow(cam, *o);

  tg.colour.copyTo(bgr);
  m.postProcess(frame, bgr);
  m.frames++;

  if (!views) return;
  views->clear();
  const int W = tg.colour.cols, H = tg.colour.rows;
  // Visible pixels per object from the id buffer.
  std::map<uint16_t, std::pair<int, cv::Rect>> visible;
  for (int y = 0; y < H; y++) {
    const uint16_t* row = tg.id.ptr<uint16_t>(y);
    for (int x = 0; x < W; x++) {
      if (!row[x]) continue;
      auto& v = visible[row[x]];
      if (v.first == 0) v.second = cv::Rect(x, y, 1, 1);
      else v.second |= cv::Rect(x, y, 1, 1);
      v.first++;
    }
  }
  for (const ObjectState& o : frame.objects) {
    auto b = bounds.find(o.index);
    if (b == bounds.end()) continue;
    const uint16_t id = objectId(o.index);
    const int total = tg.coverage.count(id) ? tg.coverage[id] : 0;
    if (total == 0) continue;
    ObjectView v;
    v.index = o.index;
    // Pixels whose centres fall inside the projected extent.
    const cv::Rect2d& r = b->second;
    const int x0 = std::max(0, int(std::ceil(r.x))), y0 = std::max(0, int(std::ceil(r.y)));
    const int x1 = std::min(W - 1, int(std::floor(r.x + r.width)));
    const int y1 = std::min(H - 1, int(std::floor(r.y + r.height)));
    if (x1 < x0 || y1 < y0) continue;
    v.box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    auto vis = visible.find(id);
    const int seen = vis == visible.end() ? 0 : vis->second.first;
    if (vis != visible.end()) v.visible_box = vis->second.second;
    v.pixels = total;
    v.occlusion = clamp01(1.0 - double(seen) / double(total));
    const double rx = o.pose.x - cam.ego.x, rz = o.pose.z - cam.ego.z;
    v.ego_x = rx * cam.ch - rz * cam.sh;
    v.ego_z = rx * cam.sh + rz * cam.ch;
    v.range = std::hypot(rx, rz);
    views->push_back(v);
  }
}

}  // namespace ppd::sim
