// MOTChallenge CSV: one box a line, `frame,id,x,y,w,h,conf,...`. Ground
// truth of MOT15 has ten values (the last three are world coordinates, -1 in
// 2D sequences); ground truth of MOT16 and later has nine: `...,conf,class,
// visibility`. Detections carry id -1 and the detector's score as conf;
// tracker results carry the track id.
#pragma once

#include <opencv2/core.hpp>

#include <iosfwd>
#include <string>
#include <vector>

namespace ppd::track {

struct MotBox {
  int frame = 0;
  int id = -1;
  cv::Rect2d box;           // left, top, width, height in pixels
  double confidence = 1;    // gt: 0 marks a box not to score; det: the score
  int class_id = -1;        // MOT16-style (nine values) ground truth only, else -1
  double visibility = -1;   // likewise
};

// Values may be separated by commas, spaces or tabs; blank lines are
// skipped. A line with fewer than six numbers, a non-integer or negative
// frame, a non-integer id, a non-finite or negative box value throws
// std::runtime_error naming the file and line. Rows stay in file order.
std::vector<MotBox> parseMotCsv(std::istream& in, const std::string& name = "input");
std::vector<MotBox> readMotCsv(const std::string& path);
// Ten values a line, conf as given, -1 for the rest (the MOTChallenge result layout).
void writeMotCsv(std::ostream& out, const std::vector<MotBox>& boxes);
void writeMotCsv(const std::string& path, const std::vector<MotBox>& boxes);

}  // namespace ppd::track
