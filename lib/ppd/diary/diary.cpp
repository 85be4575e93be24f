// ppd::diary::Diary: picks the backend by the location's form and keeps what
// both backends share, the buffer of samples and totals (bounded, kept while
// commits fail), the read-only mode and the checks of a mark.
#include "backend.hpp"

#include <chrono>

namespace ppd::diary {

namespace {

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// "file:PATH" and "file://PATH" are the path itself.
std::string filePath(const std::string& location) {
  if (startsWith(location, "file://")) return location.substr(7);
  if (startsWith(location, "file:")) return location.substr(5);
  return location;
}

}  // namespace

bool Diary::isServerLocation(const std::string& location) {
  return startsWith(location, "postgresql://") || startsWith(location, "postgres://");
}

Diary::Diary(const std::string& location, Mode mode, int64_t max_bytes)
    : path_(location),
      mode_(mode),
      backend_(isServerLocation(location) ? openPostgres(location, mode)
                                          : openSqlite(filePath(location), mode, max_bytes)) {}

Diary::Diary(std::unique_ptr<DiaryBackend> backend, Mode mode)
    : path_(backend->name()), mode_(mode), backend_(std::move(backend)) {}

Diary::~Diary() {
  if (mode_ != Mode::ReadWrite) return;
  try {
    commit();
  } catch (const DiaryError&) {
    // Nothing to tell anyone any more: the caller saw the earlier failures.
  }
}

void Diary::requireWritable() const {
  if (mode_ != Mode::ReadWrite) throw DiaryError(DiaryError::Kind::ReadOnly, backend_->name() + " is open read-only");
}

void Diary::clearPending() {
  pending_.clear();
  pending_totals_.clear();
}

int64_t Diary::beginDrive(const DriveInfo& info) {
  requireWritable();
  return backend_->beginDrive(info);
}

void Diary::addSample(int64_t drive_id, const TrajectorySample& s) {
  if (pending_.size() >= kMaxPendingSamples) {
    // Commits have been failing for a while; memory stays bounded.
    pending_.erase(pending_.begin(), pending_.begin() + kMaxPendingSamples / 10);
    dropped_ += kMaxPendingSamples / 10;
  }
  pending_.emplace_back(drive_id, s);
}

void Diary::setTotals(int64_t drive_id, const DriveTotals& totals) { pending_totals_[drive_id] = totals; }

void Diary::commit() {
  if (mode_ != Mode::ReadWrite || (pending_.empty() && pending_totals_.empty())) return;
  backend_->commit({pending_, pending_totals_});
  clearPending();
}

void Diary::putEvent(const Event& e, const std::vector<Track>& actor_tracks) {
  requireWritable();
  backend_->putEvent(e, actor_tracks, {pending_, pending_totals_});
  clearPending();
}

void Diary::addClip(int64_t drive_id, uint64_t event_id, const Clip& clip) {
  requireWritable();
  backend_->addClip(drive_id, event_id, clip);
}

void Diary::addGap(const Gap& gap) {
  requireWritable();
  backend_->addGap(gap, {pending_, pending_totals_});
  clearPending();
}

int64_t Diary::putMark(const Mark& m) {
  requireWritable();
  const std::string& name = backend_->name();
  const bool stretch = !m.event_id;
  if (stretch ? m.kind != "event" : (m.kind != "reviewed" && m.kind != "false-alarm"))
    throw DiaryError(DiaryError::Kind::Other,
                     name + ": an event is marked \"reviewed\" or \"false-alarm\", a stretch \"event\"; not \"" +
                         m.kind + "\"");
  if (stretch && (m.event.empty() || m.start_running_ns == kNoTime || m.end_running_ns == kNoTime ||
                  m.start_running_ns < 0 || m.end_running_ns <= m.start_running_ns))
    throw DiaryError(DiaryError::Kind::Other, name + ": a marked stretch needs a name and an end after its start");
  Mark stamped = m;
  if (stamped.marked_wall_ns == kNoTime)
    stamped.marked_wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch()).count();
  return backend_->putMark(stamped);
}

bool Diary::removeMark(int64_t drive_id, uint64_t event_id) {
  requireWritable();
  return backend_->removeMark(drive_id, event_id);
}

bool Diary::removeMark(int64_t mark_id) {
  requireWritable();
  return backend_->removeMark(mark_id);
}

std::vector<Drive> Diary::drives() const { return backend_->drives(); }
std::optional<Drive> Diary::drive(int64_t id) const { return backend_->drive(id); }
std::vector<Event> Diary::events(const EventFilter& f) const { return backend_->events(f); }
std::vector<TrajectorySample> Diary::trajectory(int64_t drive_id) const { return backend_->trajectory(drive_id); }
double Diary::odometerAt(int64_t drive_id, double t) const { return backend_->odometerAt(drive_id, t); }
std::vector<Track> Diary::tracks(int64_t drive_id) const { return backend_->tracks(drive_id); }
std::vector<Mark> Diary::marks(std::optional<int64_t> drive_id) const { return backend_->marks(drive_id); }
std::vector<Gap> Diary::gaps(std::optional<int64_t> drive_id) const { return backend_->gaps(drive_id); }
std::string Diary::check() const { return backend_->check(); }
int Diary::schemaVersion() const { return backend_->schemaVersion(); }

Summary Diary::summary(std::optional<int64_t> drive_id) const {
  Summary s = backend_->summary(drive_id);
  for (const Gap& g : gaps(drive_id)) {
    s.gaps++;
    s.gap_time += g.seconds();
  }
  return s;
}

}  // namespace ppd::diary
