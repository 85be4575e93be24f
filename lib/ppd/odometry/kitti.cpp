#include "ppd/odometry/kitti.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ppd::odo {

std::vector<KittiPose> readKittiPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read poses \"" + path + "\"");
  std::vector<KittiPose> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    n++;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    KittiPose p = KittiPose::eye();
    for (int i = 0; i < 12; i++)
      if (!(ss >> p(i / 4, i % 4)))
        throw std::runtime_error(path + ":" + std::to_string(n) + ": a pose is 12 numbers");
    out.push_back(p);
  }
  return out;
}

void writeKittiPose(std::FILE* f, const cv::Matx34d& p) {
  for (int i = 0; i < 12; i++) std::fprintf(f, i < 11 ? "%.9e " : "%.9e\n", p(i / 4, i % 4));
}

Intrinsics readKittiCalibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read calibration \"" + path + "\"");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("P0:", 0) != 0) continue;
    std::istringstream ss(line.substr(3));
    double P[12];
    for (double& v : P)
      if (!(ss >> v)) throw std::runtime_error(path + ": P0 needs 12 numbers");
    Intrinsics k;
    k.fx = P[0];
    k.cx = P[2];
    k.fy = P[5];
    k.cy = P[6];
    if (!(k.fx > 0 && k.fy > 0)) throw std::runtime_error(path + ": P0 has no focal length");
    return k;
  }
  throw std::runtime_error(path + ": no P0 line");
}

namespace {

// The text of an OpenCV YAML/XML/JSON file, checked before cv::FileStorage
// parses it: OpenCV 4.6's YAML parser loops for ever on some broken
// indentation (a first key indented, a later line less so: found by
// fuzz-calibration, fuzz/corpus/calibration/hang-yaml-dedent-below-root.yaml),
// and calibration files are small.
std::string readCalibrationText(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + std::string(what) + " \"" + path + "\"");
  constexpr std::size_t kMaxBytes = 1 << 20;
  std::string text(kMaxBytes + 1, '\0');
  in.read(text.data(), std::streamsize(text.size()));
  text.resize(std::size_t(in.gcount()));
  if (text.size() > kMaxBytes) throw std::runtime_error(path + ": larger than 1 MB, not a " + what);
  if (text.rfind("%YAML", 0) == 0) {
    // Every line's content must be indented at least as deep as the first's.
    std::size_t first_indent = std::string::npos, pos = 0;
    bool in_document = false;
    int line_no = 0;
    while (pos < text.size()) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      const std::string_view line(text.data() + pos, end - pos);
      pos = end + 1;
      line_no++;
      if (line_no == 1) continue;  // the %YAML directive
      const std::size_t indent = line.find_first_not_of(" \t\r");
      if (indent == std::string_view::npos || line[indent] == '#') continue;
      if (!in_document && line.substr(indent, 3) == "---") {
        in_document = true;
        continue;
      }
      if (first_indent == std::string::npos)
        first_indent = indent;
      else if (indent < first_indent)
        throw std::runtime_error(path + ": line " + std::to_string(line_no) + " is indented less than the first key");
    }
  }
  return text;
}

// A 3x3 matrix from an OpenCV FileStorage node written as cv::Mat
// (!!opencv-matrix: rows, cols, dt, data), or nothing when `node` is none.
// Read element by element after checking the shape: cv::read(FileNode, Mat)
// allocates rows x cols as the file declares them before it looks at the
// data, so a file saying "cols: 1e9" would take gigabytes.
std::optional<cv::Matx33d> readMatrix3x3(const cv::FileNode& node, const std::string& what) {
  if (node.empty() || node.isNone()) return std::nullopt;
  if (!node.isMap()) throw std::runtime_error(what + " must be a 3x3 matrix");
  const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
  if (!rows.isInt() || !cols.isInt() || int(rows) != 3 || int(cols) != 3)
    throw std::runtime_error(what + " must be a 3x3 matrix");
  if (!data.isSeq() || data.size() != 9) throw std::runtime_error(what + " must hold 9 numbers");
  cv::Matx33d m;
  for (int i = 0; i < 9; i++) {
    const cv::FileNode v = data[i];
    if (!v.isReal() && !v.isInt()) throw std::runtime_error(what + " must hold 9 numbers");
    m.val[i] = v.isInt() ? double(int(v)) : double(v);
  }
  return m;
}

}  // namespace

Intrinsics readCalibration(const std::string& path) { return readCameraCalibration(path).intrinsics; }

CameraCalibration readCameraCalibration(const std::string& path) {
  CameraCalibration out;
  {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read calibration \"" + path + "\"");
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("P0:", 0) == 0) {
        out.intrinsics = readKittiCalibration(path);
        return out;
      }
  }
  Intrinsics& k = out.intrinsics;
  try {
    cv::FileStorage fs(readCalibrationText(path, "calibration"), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw std::runtime_error(path + ": neither a KITTI calib.txt nor an OpenCV YAML/XML/JSON file");
    if (const auto m = readMatrix3x3(fs["camera_matrix"], path + ": camera_matrix")) {
      k.fx = (*m)(0, 0);
      k.fy = (*m)(1, 1);
      k.cx = (*m)(0, 2);
      k.cy = (*m)(1, 2);
    } else {
      fs["fx"] >> k.fx;
      fs["fy"] >> k.fy;
      fs["cx"] >> k.cx;
      fs["cy"] >> k.cy;
    }
    fs["image_width"] >> k.width;
    fs["image_height"] >> k.height;
    const cv::FileNode height = fs["camera_height"], pitch = fs["camera_pitch_deg"];
    if (!height.empty()) {
      height >> out.camera_height;
      if (!(out.camera_height > 0 && out.camera_height < 100))
        throw std::runtime_error(path + ": camera_height is not a height in metres");
    }
    if (!pitch.empty()) {
      double deg = NAN;
      pitch >> deg;
      if (!(std::abs(deg) < 45)) throw std::runtime_error(path + ": camera_pitch_deg is not a pitch in degrees");
      out.camera_pitch = deg * CV_PI / 180;
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a readable calibration file (" + e.msg + ")");
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenCV's parsers let some standard exceptions out on broken text
    // (std::length_error from a YAML file): still a bad file, not a crash.
    throw std::runtime_error(path + ": not a readable calibration file (" + e.what() + ")");
  }
  if (!(k.fx > 0 && k.fy > 0)) throw std::runtime_error(path + ": no focal length (camera_matrix or fx, fy)");
  return out;
}

void writeCameraCalibration(const std::string& path, const CameraEstimate& c) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
  fs.writeComment("The camera as ppd learnt it from the video (ppdodometry's self-calibration);");
  fs.writeComment("give it back with ppdodometry calibration=FILE or ppd-record --calibration FILE.");
  fs << "camera_matrix" << cv::Mat(c.intrinsics.matrix());
  fs << "image_width" << c.intrinsics.width << "image_height" << c.intrinsics.height;
  fs << "camera_height" << c.mount.height << "camera_pitch_deg" << c.mount.pitch * 180 / CV_PI;
  fs.writeComment("1-sigma uncertainties, and what each figure came from");
  fs << "focal_sigma_percent" << 100 * c.focal_sigma;
  fs << "focal_from" << (c.focal_measured ? "turns" : "prior");
  fs << "camera_height_sigma_m" << c.height_sigma;
  fs << "camera_height_from" << (c.height_measured ? "lane width" : "prior");
  fs << "camera_pitch_sigma_deg" << c.pitch_sigma * 180 / CV_PI;
  fs << "camera_pitch_from" << (c.horizon_from_lanes ? "lane lines" : c.pitch_measured ? "travel" : "prior");
}

GroundCalibration readGroundCalibration(const std::string& path) {
  GroundCalibration c;
  try {
    cv::FileStorage fs(readCalibrationText(path, "ground calibration"), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw std::runtime_error(path + ": not an OpenCV YAML/XML/JSON ground calibration");
    const auto m = readMatrix3x3(fs["image_to_ground"], path + ": image_to_ground");
    if (!m) throw std::runtime_error(path + ": image_to_ground must be a 3x3 matrix");
    c.image_to_ground = *m;
    fs["image_width"] >> c.size.width;
    fs["image_height"] >> c.size.height;
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a readable ground calibration (" + e.msg + ")");
  } catch (const std::runtime_error&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a readable ground calibration (" + e.what() + ")");
  }
  if (c.size.width <= 0 || c.size.height <= 0) throw std::runtime_error(path + ": no image_width and image_height");
  if (!(std::abs(cv::determinant(c.image_to_ground)) > 0)) throw std::runtime_error(path + ": singular homography");
  return c;
}

void writeGroundCalibration(const std::string& path, const GroundCalibration& c, double rms_m, int points) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
  fs.writeComment("image pixel (u, v, 1) -> ground (X right, Z forward, 1) in metres, up to scale");
  fs << "image_to_ground" << cv::Mat(c.image_to_ground);
  fs << "image_width" << c.size.width << "image_height" << c.size.height;
  fs << "points" << points << "rms_error_m" << rms_m;
}

std::vector<SegmentError> kittiErrors(const std::vector<KittiPose>& gt, const std::vector<KittiPose>& est,
                                      const std::vector<double>& lengths, int step) {
  const std::size_t n = std::min(gt.size(), est.size());
  std::vector<double> dist(n, 0.0);
  for (std::size_t i = 1; i < n; i++) {
    const double dx = gt[i](0, 3) - gt[i - 1](0, 3), dy = gt[i](1, 3) - gt[i - 1](1, 3),
                 dz = gt[i](2, 3) - gt[i - 1](2, 3);
    dist[i] = dist[i - 1] + std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  std::vector<SegmentError> out;
  for (double len : lengths) {
    SegmentError e;
    e.length = len;
    for (std::size_t first = 0; first < n; first += std::size_t(step)) {
      std::size_t last = first;
      while (last < n && dist[last] <= dist[first] + len) last++;
      if (last >= n) continue;
      const KittiPose dg = gt[first].inv() * gt[last];
      const KittiPose de = est[first].inv() * est[last];
      const KittiPose err = de.inv() * dg;
      const double c = std::max(-1.0, std::min(1.0, 0.5 * (err(0, 0) + err(1, 1) + err(2, 2) - 1.0)));
      const double t = std::sqrt(err(0, 3) * err(0, 3) + err(1, 3) * err(1, 3) + err(2, 3) * err(2, 3));
      e.rotation += std::acos(c) / len;
      e.translation += t / len;
      e.segments++;
    }
    if (e.segments > 0) {
      e.rotation /= e.segments;
      e.translation /= e.segments;
      out.push_back(e);
    }
  }
  return out;
}

}  // namespace ppd::odo
