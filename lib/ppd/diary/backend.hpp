// Where a Diary keeps its rows: one implementation over SQLite (a file), one
// over libpq (a PostgreSQL server). Internal to lib/diary: callers see only
// ppd::diary::Diary, which picks the backend by the location's form and owns
// what is common to both, the write buffer and its bounds, the read-only
// mode and the checks of a mark (docs/fleet.md, "One diary, two backends").
#pragma once

#include "ppd/diary/diary.hpp"

#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ppd::diary {

// The Diary's buffer, written by the backend in the same transaction as
// what goes with it; the Diary clears it once that transaction committed.
struct Pending {
  const std::vector<std::pair<int64_t, TrajectorySample>>& samples;
  const std::map<int64_t, DriveTotals>& totals;
};

// Every method throws DiaryError. Writes are called only in ReadWrite mode;
// a mark has been checked (kind, stretch) and has its marked_wall_ns.
class DiaryBackend {
 public:
  virtual ~DiaryBackend() = default;
  // The diary as error messages name it.
  virtual const std::string& name() const = 0;

  virtual int64_t beginDrive(const DriveInfo& info) = 0;
  virtual void commit(const Pending& pending) = 0;
  virtual void putEvent(const Event& e, const std::vector<Track>& actor_tracks, const Pending& pending) = 0;
  virtual void addClip(int64_t drive_id, uint64_t event_id, const Clip& clip) = 0;
  virtual void addGap(const Gap& gap, const Pending& pending) = 0;
  virtual int64_t putMark(const Mark& m) = 0;
  virtual bool removeMark(int64_t drive_id, uint64_t event_id) = 0;
  virtual bool removeMark(int64_t mark_id) = 0;

  virtual std::vector<Drive> drives() const = 0;
  virtual std::optional<Drive> drive(int64_t id) const = 0;
  virtual std::vector<Event> events(const EventFilter& f) const = 0;
  virtual std::vector<TrajectorySample> trajectory(int64_t drive_id) const = 0;
  virtual double odometerAt(int64_t drive_id, double t) const = 0;
  virtual std::vector<Track> tracks(int64_t drive_id) const = 0;
  virtual std::vector<Mark> marks(std::optional<int64_t> drive_id) const = 0;
  virtual std::vector<Gap> gaps(std::optional<int64_t> drive_id) const = 0;
  // The drives' totals and the events by type; the Diary adds the gaps.
  virtual Summary summary(std::optional<int64_t> drive_id) const = 0;
  virtual std::string check() const = 0;
  virtual int schemaVersion() const = 0;
};

std::unique_ptr<DiaryBackend> openSqlite(const std::string& path, Diary::Mode mode, int64_t max_bytes);
// Throws DiaryError (CannotOpen) when ppd was built without libpq.
std::unique_ptr<DiaryBackend> openPostgres(const std::string& uri, Diary::Mode mode);

// Stored positions are integers: centimetres, milliradians, milliseconds.
inline int64_t scaled(double v, double per_unit) { return std::llround(v * per_unit); }

}  // namespace ppd::diary
