#include "ppd/track/mot_format.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace ppd::track {

namespace {

// The numbers of one line; false if a field is not a number.
bool splitNumbers(const std::string& line, std::vector<double>& values) {
  values.clear();
  const char* p = line.c_str();
  for (;;) {
    while (*p == ' ' || *p == '\t' || *p == '\r') p++;
    if (!*p) return true;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p || errno == ERANGE) return false;
    values.push_back(v);
    p = end;
    while (*p == ' ' || *p == '\t' || *p == '\r') p++;
    if (*p == ',') p++;
    else if (*p) return false;
  }
}

bool isInteger(double v) { return std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e9; }

}  // namespace

std::vector<MotBox> parseMotCsv(std::istream& in, const std::string& name) {
  std::vector<MotBox> boxes;
  std::vector<double> v;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    number++;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto fail = [&](const char* why) {
      throw std::runtime_error(name + ":" + std::to_string(number) + ": " + why + ": '" + line + "'");
    };
    if (!splitNumbers(line, v)) fail("not a list of numbers");
    if (v.size() < 6) fail("fewer than six values (frame,id,x,y,w,h)");
    if (!isInteger(v[0]) || v[0] < 0) fail("the frame is not a non-negative integer");
    if (!isInteger(v[1])) fail("the id is not an integer");
    for (int k = 2; k < 6; k++)
      if (!std::isfinite(v[k])) fail("a box value is not finite");
    if (v[4] < 0 || v[5] < 0) fail("negative box size");
    MotBox b;
    b.frame = static_cast<int>(v[0]);
    b.id = static_cast<int>(v[1]);
    b.box = cv::Rect2d(v[2], v[3], v[4], v[5]);
    if (v.size() > 6) b.confidence = v[6];
    if (v.size() == 9) {
      b.class_id = isInteger(v[7]) ? static_cast<int>(v[7]) : -1;
      b.visibility = v[8];
    }
    boxes.push_back(b);
  }
  return boxes;
}

std::vector<MotBox> readMotCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  return parseMotCsv(in, path);
}

void writeMotCsv(std::ostream& out, const std::vector<MotBox>& boxes) {
  char line[256];
  for (const MotBox& b : boxes) {
    std::snprintf(line, sizeof line, "%d,%d,%.4f,%.4f,%.4f,%.4f,%.6g,-1,-1,-1\n", b.frame, b.id, b.box.x, b.box.y,
                  b.box.width, b.box.height, b.confidence);
    out << line;
  }
}

void writeMotCsv(const std::string& path, const std::vector<MotBox>& boxes) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  writeMotCsv(out, boxes);
  if (!out) throw std::runtime_error("error writing " + path);
}

}  // namespace ppd::track
