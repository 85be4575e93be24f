// What a drive's recorder keeps of a stream of frames, without GStreamer:
// the drive's row with its wall clock, the ego trajectory sampled by time
// and distance, the totals summed frame by frame, the recent path of every
// track (so that an event recognised after its end still finds where its
// actors went), the events with their actors' tracks, the gaps and the
// clips, and a commit every so often. ppddiarysink is its adapter: it
// reads the metas of each buffer and calls in, in the order of the
// stream (docs/diary.md).
//
// The writes go to a DiaryWriter (writer.hpp), which owns the queues of
// what the diary has not taken yet and retries them; the recorder decides
// what to write and when. Without a writer (no location, or one that
// cannot be written) the recorder still follows the drive and writes
// nothing. Not thread-safe: its owner serialises the calls.
#pragma once

#include "ppd/diary/diary.hpp"
#include "ppd/diary/writer.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ppd::diary {

struct RecorderOptions {
  double sample_interval = 0.5;  // s: a trajectory sample at least this often
  double sample_distance = 5.0;  // m: ... or at least this far apart
  double commit_interval = 2.0;  // s of running time between commits of the trajectory
  double stopped_speed = 0.5;    // m/s: a frame slower than this stands still until the next
  double track_history = 60.0;   // s of a track's path kept, and how long a gone track is remembered
  double track_sample = 0.5;     // s between a track's kept positions
};

// A frame's ego pose, as the odometry measured it (drive frame).
struct Pose {
  double x = 0, z = 0, yaw = 0, speed = 0;
  bool valid = false;  // false: no measurement (the stream's first frame)
};

// A track on a frame.
struct TrackObservation {
  uint64_t id = 0;
  bool tentative = false;  // not confirmed yet: not kept
  std::string object_class = "none", vehicle_type = "none";
  int64_t first_seen_ns = kNoTime, last_seen_ns = kNoTime;
  double world_x = 0, world_z = 0;  // drive frame, m; not finite when not known
};

// How opening a location for a drive went.
struct OpenedWriter {
  std::unique_ptr<DiaryWriter> writer;  // none: nothing of the drive can be saved
  std::optional<DiaryError> error;      // the failure at opening, if any (to be told)
  // The file is not a diary this program may write (someone else's,
  // damaged or newer): the drive must not start, and the file is unchanged.
  bool refused = false;
};

// Opens `location` for a drive. A diary that opens gets a writer; a
// failure that may pass (a lock held, a full disk, a server down) too, which
// opens it again at each retry and does not tell that first failure again;
// a location that cannot be written (read-only, cannot be created) gets
// none; a file that is not a usable diary is refused.
OpenedWriter openWriter(const std::string& location, int64_t max_bytes, DiaryWriter::Listener listener,
                        WriterOptions options = {});

// A storage failure in words, for the user of a recorder (ppddiarysink's
// warnings): what failed at `location` while writing `doing` ("the drive",
// "an event", ...), and what becomes of it.
std::string failureText(DiaryError::Kind kind, const std::string& location, const std::string& doing);

class DriveRecorder {
 public:
  explicit DriveRecorder(std::unique_ptr<DiaryWriter> writer, RecorderOptions options = {});
  DriveRecorder(const DriveRecorder&) = delete;
  DriveRecorder& operator=(const DriveRecorder&) = delete;

  // None when nothing is being saved. For waiting on it, its counts and the drive's id.
  DiaryWriter* writer() const { return writer_.get(); }
  bool started() const { return started_; }
  // The drive's row id; 0 until it is written, or without a writer.
  int64_t driveId() const { return writer_ ? writer_->driveId() : 0; }

  // The drive begins at the first frame, at running time `running_ns`:
  // its wall clock at running time 0 is the frame's reference time
  // (`reference_wall_ns`, Unix ns) when it has one (kNoTime: none), else
  // the system's (`system_wall_ns`). Later calls are ignored.
  void beginDrive(DriveInfo info, int64_t running_ns, int64_t reference_wall_ns, int64_t system_wall_ns);
  // A frame's ego pose at running time `t` (s): the totals, and a
  // trajectory sample when one is due.
  void onPose(double t, const Pose& pose);
  // The tracks on the frame at `t` (call on every frame, with none when it
  // has none: a gone track is forgotten after `track_history`).
  void onTracks(double t, const std::vector<TrackObservation>& tracks);
  // An event, new or an update by its id, with the kept tracks of its actors.
  void onEvent(const Event& e);
  // A stretch without video: not counted as driving or standing. False
  // when it lacks its times (or ends before it starts) and is not stored.
  bool onGap(const Gap& gap);
  // A clip of an event (stored once the event is). False without a path.
  bool onClip(uint64_t event_id, const Clip& clip);
  // The end of the frame at `t`: the trajectory is committed every `commit_interval`.
  void endFrame(double t);
  // The end of the drive: the totals as of the last frame, and a commit.
  void endDrive();

  const DriveTotals& totals() const { return totals_; }
  // Kept tracks now (for tests and debugging).
  std::size_t trackCount() const { return tracks_.size(); }

 private:
  struct KeptTrack {
    Track track;
    double last_update = 0;  // running time, s
  };

  std::unique_ptr<DiaryWriter> writer_;
  const RecorderOptions options_;
  bool started_ = false;

  std::optional<Pose> last_pose_;  // none before the first pose and after a gap
  double last_t_ = 0;
  DriveTotals totals_;
  std::optional<double> sample_t_;  // none before the first sample
  double sample_odometer_ = 0;
  double commit_t_ = 0;

  std::map<uint64_t, KeptTrack> tracks_;
  double tracks_pruned_t_ = 0;
};

}  // namespace ppd::diary
