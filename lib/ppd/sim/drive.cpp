#include "ppd/sim/drive.hpp"

#include <cmath>
#include <stdexcept>

namespace ppd::sim {

Drive::Drive(std::vector<Scenario> chapters) : chapters_(std::move(chapters)) {
  if (chapters_.empty()) throw ScenarioError("a drive needs at least one scenario");
  camera_ = chapters_.front().camera;
  setFps(camera_.fps());
}

Drive Drive::random(const std::vector<std::string>& files, uint64_t seed, double duration) {
  if (files.empty()) throw ScenarioError("a random drive needs scenario files to draw from");
  Random rng(seed);
  std::vector<Scenario> chapters;
  double total = 0;
  while (total < duration) {
    const std::string& f = files[std::size_t(rng.below(int(files.size())))];
    Scenario s = Scenario::load(f, rng.next());
    total += s.duration;
    chapters.push_back(std::move(s));
  }
  // Every chapter films with the first one's camera.
  for (Scenario& s : chapters) s.camera = chapters.front().camera;
  return Drive(std::move(chapters));
}

Drive Drive::sequence(const std::vector<std::string>& files, uint64_t seed) {
  if (files.empty()) throw ScenarioError("no scenario given");
  std::vector<Scenario> chapters;
  uint64_t chapter_seed = seed;
  for (const std::string& f : files) {
    chapters.push_back(Scenario::load(f, chapter_seed));
    // Each chapter its own randomness, all from the one seed.
    chapter_seed = chapter_seed * 6364136223846793005ull + 1442695040888963407ull;
  }
  for (Scenario& s : chapters) s.camera = chapters.front().camera;
  return Drive(std::move(chapters));
}

void Drive::setFps(double fps) {
  if (!(fps > 0)) throw ScenarioError("the frame rate must be positive");
  fps_ = fps;
  chapter_first_.clear();
  frame_count_ = 0;
  started_ = false;
  events_.clear();
  events_chapters_ = 0;
  // A chapter's length depends on the speed the one before leaves the ego at
  // (its lead-in, see simulateChapter), so the drive is laid out by simulating
  // it once; that also labels every chapter's events.
  for (std::size_t c = 0; c < chapters_.size(); c++) {
    chapter_first_.push_back(frame_count_);
    startChapter(c);
    frame_count_ += (long long)current_.frames.size();
  }
}

double Drive::chapterDuration(std::size_t c) const {
  const long long end = c + 1 < chapter_first_.size() ? chapter_first_[c + 1] : frame_count_;
  return double(end - chapter_first_.at(c)) / fps_;
}

void Drive::startChapter(std::size_t c) {
  ChapterStart start;
  start.first_frame = chapter_first_[c];
  start.t0 = double(start.first_frame) / fps_;
  Road road;
  if (c == 0) {
    // The drive frame is the ego's start pose: put the road so that the ego's
    // lane centre passes through the origin heading +z.
    const Scenario& s = chapters_[0];
    Road probe(s.road, Pose2{});
    const double d = probe.laneOffset(s.ego.lane);
    road = Road(s.road, Pose2{-d, 0, 0});
  } else {
    // Go on from where the previous chapter left the ego, on its own road from there.
    const EgoState& next = current_.next_ego;
    const Scenario& s = chapters_[c];
    start.ego_s = next.s;
    start.ego_speed = next.speed;
    start.ego_distance = next.distance;
    int objects = 0;
    for (const FrameState& f : current_.frames)
      for (const ObjectState& o : f.objects) objects = std::max(objects, o.index + 1);
    start.first_object = objects;
    RoadSpec spec = s.road;
    const LeadIn lead_in = leadIn(s, next.speed, fps_);
    if (lead_in.frames > 0) spec.segments.insert(spec.segments.begin(), RoadSegment{lead_in.distance, 0.0});
    road = current_.road.continuedWith(next.s, spec);
  }
  current_ = simulateChapter(chapters_[c], road, fps_, start);
  for (FrameState& f : current_.frames) f.chapter = int(c);
  chapter_ = c;
  started_ = true;
  if (c == events_chapters_) {
    for (LabelledEvent& e : labelEvents(current_)) events_.push_back(std::move(e));
    events_chapters_++;
  }
}

const FrameState& Drive::frame(long long n) {
  if (n < 0 || n >= frame_count_) throw std::out_of_range("frame beyond the drive");
  std::size_t c = chapter_first_.size() - 1;
  while (chapter_first_[c] > n) c--;
  if (!started_ || c < chapter_) {
    // Back to the start: chapters depend on the ones before them.
    for (std::size_t i = 0; i <= c; i++) startChapter(i);
  } else {
    while (chapter_ < c) startChapter(chapter_ + 1);
  }
  return current_.frames[std::size_t(n - chapter_first_[c])];
}

}  // namespace ppd::sim
