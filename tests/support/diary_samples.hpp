// What the diary tests write: a fresh file's path, the drives' wall clock,
// and an event of a given type, time, speed and place.
#pragma once

#include "ppd/diary/diary.hpp"
#include "temp_dir.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>

namespace ppd::test {

constexpr int64_t kSecond = 1000000000;
constexpr int64_t kStart = 1765000000LL * kSecond;  // the drive's wall clock at running time 0

// `name` in a new temporary folder.
inline std::string freshDiaryPath(const std::string& name) {
  const std::string path = tempPath(name, "ppd-diary-test");
  EXPECT_FALSE(path.empty()) << "no temporary folder";
  return path;
}

// A complete event from `start` to `end` s at `speed` m/s, from (x, z)
// straight on along z.
inline diary::Event makeEvent(int64_t drive, uint64_t id, const std::string& type, double start, double end,
                              double speed, double x, double z) {
  diary::Event e;
  e.drive_id = drive;
  e.event_id = id;
  e.type = type;
  e.complete = true;
  e.start_running_ns = int64_t(start * kSecond);
  e.end_running_ns = int64_t(end * kSecond);
  e.start_stream_ns = e.start_running_ns;
  e.end_stream_ns = e.end_running_ns;
  e.confidence = 0.9;
  e.cause = "none";
  e.mean_speed = speed;
  e.distance = speed * (end - start);
  e.start_x = x;
  e.start_z = z;
  e.end_x = x;
  e.end_z = z + e.distance;
  return e;
}

}  // namespace ppd::test
