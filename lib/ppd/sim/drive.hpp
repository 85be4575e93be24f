// A drive: one scenario, or several strung together as chapters, with its
// ground-truth events. Laid out by simulating it once, then simulated chapter
// by chapter as frames are asked for (memory stays bounded however long the
// drive).
#pragma once

#include "ppd/sim/labels.hpp"
#include "ppd/sim/scenario.hpp"
#include "ppd/sim/world.hpp"

#include <string>
#include <vector>

namespace ppd::sim {

class Drive {
 public:
  // The chapters in order; the drive's camera is the first chapter's.
  explicit Drive(std::vector<Scenario> chapters);
  // Scenarios drawn at random (with `seed`) from `files` until `duration` seconds.
  static Drive random(const std::vector<std::string>& files, uint64_t seed, double duration);
  // The scenario `files` in order, the first sampled with `seed` and each
  // next with a seed drawn from it; all film with the first one's camera.
  static Drive sequence(const std::vector<std::string>& files, uint64_t seed);

  const CameraSpec& camera() const { return camera_; }
  // Frames are simulated at this rate (by default the camera's).
  void setFps(double fps);
  double fps() const { return fps_; }
  long long frameCount() const { return frame_count_; }
  double duration() const { return double(frame_count_) / fps_; }

  // Frame n. Asking for frames in order is cheap; going back re-simulates.
  const FrameState& frame(long long n);
  // The road of the chapter of the frame last returned.
  const Road& road() const { return current_.road; }
  // The drive's events, in drive time.
  const std::vector<LabelledEvent>& events() const { return events_; }
  const std::vector<Scenario>& chapters() const { return chapters_; }
  // Chapter c's length: its scenario's duration, plus its lead-in when the
  // chapter before left the ego at another speed.
  double chapterDuration(std::size_t c) const;

 private:
  void startChapter(std::size_t c);

  std::vector<Scenario> chapters_;
  CameraSpec camera_;
  double fps_ = 30;
  long long frame_count_ = 0;
  std::vector<long long> chapter_first_;  // first frame of each chapter
  std::size_t chapter_ = 0;
  bool started_ = false;
  ChapterTrajectory current_;
  std::vector<LabelledEvent> events_;
  std::size_t events_chapters_ = 0;  // chapters whose events are in events_
};

}  // namespace ppd::sim
