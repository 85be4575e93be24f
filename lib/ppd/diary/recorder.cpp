// ppd::diary::DriveRecorder: what a drive's frames leave in the diary.
#include "ppd/diary/recorder.hpp"

#include <cmath>
#include <iterator>
#include <string>
#include <utility>

namespace ppd::diary {

OpenedWriter openWriter(const std::string& location, int64_t max_bytes, DiaryWriter::Listener listener,
                        WriterOptions options) {
  OpenedWriter out;
  std::unique_ptr<Diary> diary;
  try {
    diary = std::make_unique<Diary>(location, Diary::Mode::ReadWrite, max_bytes);
  } catch (const DiaryError& e) {
    out.error = e;
    switch (e.kind()) {
      case DiaryError::Kind::Corrupt:
      case DiaryError::Kind::NewerSchema:
        out.refused = true;
        return out;
      case DiaryError::Kind::ReadOnly:
      case DiaryError::Kind::CannotOpen:
        return out;
      default:
        // The writer opens it again at each retry; this failure is the
        // caller's to tell, so the writer tells only the recovery.
        options.failing = true;
        break;
    }
  }
  out.writer = std::make_unique<DiaryWriter>(std::move(diary), location, max_bytes, std::move(listener), options);
  return out;
}

std::string failureText(DiaryError::Kind kind, const std::string& location, const std::string& doing) {
  const std::string diary = "the diary \"" + location + "\"";
  switch (kind) {
    case DiaryError::Kind::Full:
      return "No space left on device for " + diary + ": " + doing +
             " is not saved yet (kept and retried while the drive goes on).";
    case DiaryError::Kind::Busy:
      return "The" + diary.substr(3) + " has been locked by another program for more than " +
             std::to_string(Diary::kBusyTimeoutMs / 1000) + " s: " + doing + " is not saved yet (kept and retried).";
    case DiaryError::Kind::ReadOnly:
    case DiaryError::Kind::CannotOpen:
      return "Cannot write " + diary + ": " + doing + " is not being saved.";
    case DiaryError::Kind::Corrupt:
    case DiaryError::Kind::NewerSchema:
      return "The diary file \"" + location + "\" is not usable: " + doing + " is not being saved.";
    default:
      return "Writing " + diary + " failed: " + doing + " is not saved yet (kept and retried).";
  }
}

DriveRecorder::DriveRecorder(std::unique_ptr<DiaryWriter> writer, RecorderOptions options)
    : writer_(std::move(writer)), options_(options) {}

void DriveRecorder::beginDrive(DriveInfo info, int64_t running_ns, int64_t reference_wall_ns,
                               int64_t system_wall_ns) {
  if (started_) return;
  started_ = true;
  const int64_t rt = running_ns == kNoTime ? 0 : running_ns;
  if (reference_wall_ns >= 0) {
    info.start_wall_ns = reference_wall_ns - rt;
    info.wall_clock = "reference";
  } else {
    info.start_wall_ns = system_wall_ns - rt;
    info.wall_clock = "system";
  }
  if (writer_) writer_->beginDrive(info);
}

void DriveRecorder::onPose(double t, const Pose& pose) {
  if (last_pose_ && t > last_t_) {
    // The interval since the last frame is the last frame's: driving or stopped.
    const double dt = t - last_t_;
    totals_.duration += dt;
    // A frame with no measurement (the stream's first) is not a stop.
    if (last_pose_->valid && std::fabs(last_pose_->speed) < options_.stopped_speed) totals_.stopped += dt;
    totals_.distance += std::hypot(pose.x - last_pose_->x, pose.z - last_pose_->z);
  }
  last_pose_ = pose;
  last_t_ = t;

  const bool due = !sample_t_ || t - *sample_t_ >= options_.sample_interval ||
                   totals_.distance - sample_odometer_ >= options_.sample_distance;
  if (!due) return;
  sample_t_ = t;
  sample_odometer_ = totals_.distance;
  if (!writer_) return;
  TrajectorySample s;
  s.t = t;
  s.x = pose.x;
  s.z = pose.z;
  s.yaw = pose.yaw;
  s.speed = pose.speed;
  s.odometer = totals_.distance;
  s.stopped = totals_.stopped;
  writer_->addSample(s);
  writer_->setTotals(totals_);
}

void DriveRecorder::onTracks(double t, const std::vector<TrackObservation>& tracks) {
  for (const TrackObservation& o : tracks) {
    if (o.tentative) continue;
    KeptTrack& kept = tracks_[o.id];
    Track& tr = kept.track;
    tr.track_id = o.id;
    tr.object_class = o.object_class;
    tr.vehicle_type = o.vehicle_type;
    if (tr.first_seen_ns == kNoTime) tr.first_seen_ns = o.first_seen_ns;
    tr.last_seen_ns = o.last_seen_ns;
    kept.last_update = t;
    const bool due = tr.samples.empty() || t - tr.samples.back().t >= options_.track_sample;
    if (!due || !std::isfinite(o.world_x) || !std::isfinite(o.world_z)) continue;
    tr.samples.push_back({t, o.world_x, o.world_z});
    while (!tr.samples.empty() && t - tr.samples.front().t > options_.track_history)
      tr.samples.erase(tr.samples.begin());
  }
  // Once a second: forget tracks gone for longer than any event looks back.
  if (t - tracks_pruned_t_ < 1.0) return;
  tracks_pruned_t_ = t;
  for (auto it = tracks_.begin(); it != tracks_.end();)
    it = t - it->second.last_update > options_.track_history ? tracks_.erase(it) : std::next(it);
}

void DriveRecorder::onEvent(const Event& e) {
  if (!writer_ || !started_) return;
  std::vector<Track> actors;
  for (uint64_t id : e.actors) {
    const auto it = tracks_.find(id);
    if (it != tracks_.end()) actors.push_back(it->second.track);
  }
  writer_->putEvent(e, std::move(actors));
}

bool DriveRecorder::onGap(const Gap& gap) {
  last_pose_.reset();
  if (!writer_ || !started_) return true;
  if (gap.start_running_ns == kNoTime || gap.end_running_ns == kNoTime || gap.end_running_ns < gap.start_running_ns)
    return false;
  writer_->addGap(gap);
  return true;
}

bool DriveRecorder::onClip(uint64_t event_id, const Clip& clip) {
  if (clip.path.empty()) return false;
  if (writer_) writer_->addClip(event_id, clip);
  return true;
}

void DriveRecorder::endFrame(double t) {
  if (!started_ || !writer_ || t - commit_t_ < options_.commit_interval) return;
  commit_t_ = t;
  writer_->commit();
}

void DriveRecorder::endDrive() {
  if (!writer_) return;
  // Samples carry the totals only every sample-interval: the drive's last
  // frames would be missing from its distance (KITTI 00: 3 % short).
  if (last_pose_) writer_->setTotals(totals_);
  writer_->commit();
}

}  // namespace ppd::diary
