// Copying drives from one diary into another (ppd-diary import: a car's
// SQLite diary into its fleet's shared one), through the Diary interface
// alone, so that any backend goes into any other.
#include "ppd/diary/diary.hpp"

#include <algorithm>
#include <set>

namespace ppd::diary {

namespace {

// Samples written between commits: well under the Diary's buffer bound.
constexpr std::size_t kSamplesACommit = 5000;

bool sameDrive(const DriveInfo& a, const DriveInfo& b) {
  return a.vehicle == b.vehicle && a.start_wall_ns == b.start_wall_ns && a.source_uri == b.source_uri;
}

}  // namespace

ImportResult importDrives(const Diary& from, Diary& into, const ImportOptions& options) {
  ImportResult result;
  std::vector<Drive> there = into.drives();
  for (const Drive& drive : from.drives()) {
    DriveInfo info = drive.info;
    if (!info.vehicle) info.vehicle = options.vehicle;
    if (!info.driver) info.driver = options.driver;
    // A drive imported before (perhaps only in part, by a run that was
    // stopped): completed, nothing written twice.
    const auto found =
        std::find_if(there.begin(), there.end(), [&](const Drive& d) { return sameDrive(d.info, info); });
    int64_t id;
    if (found != there.end()) {
      id = found->id;
      result.drives_found++;
    } else {
      id = into.beginDrive(info);
      there.push_back({id, info, {}});
      result.drives_added++;
    }

    // Samples, totals and clips are keyed (a sample by its time, a clip by
    // its path): writing them again leaves the rows as they were.
    std::size_t n = 0;
    for (const TrajectorySample& s : from.trajectory(drive.id)) {
      into.addSample(id, s);
      if (++n % kSamplesACommit == 0) into.commit();
    }
    into.setTotals(id, drive.totals);
    into.commit();

    // An event again would count as its update: only those not there yet.
    EventFilter mine;
    mine.drive_id = id;
    std::set<uint64_t> have;
    for (const Event& e : into.events(mine)) have.insert(e.event_id);
    EventFilter theirs;
    theirs.drive_id = drive.id;
    const std::vector<Track> tracks = from.tracks(drive.id);
    for (Event e : from.events(theirs)) {
      if (!have.count(e.event_id)) {
        std::vector<Track> actors;
        for (const Track& t : tracks)
          if (std::find(e.actors.begin(), e.actors.end(), t.track_id) != e.actors.end()) actors.push_back(t);
        e.drive_id = id;
        into.putEvent(e, actors);
        result.events_added++;
      }
      for (const Clip& c : e.clips) into.addClip(id, e.event_id, c);
    }

    const std::vector<Gap> gaps_there = into.gaps(id);
    for (Gap g : from.gaps(drive.id)) {
      const bool known = std::any_of(gaps_there.begin(), gaps_there.end(), [&](const Gap& t) {
        return t.start_running_ns == g.start_running_ns && t.end_running_ns == g.end_running_ns && t.reason == g.reason;
      });
      if (known) continue;
      g.drive_id = id;
      into.addGap(g);
    }

    // An event's mark replaces the one there (the same, or an older
    // judgement); a stretch goes in once.
    const std::vector<Mark> marks_there = into.marks(id);
    for (const Mark& m : from.marks(drive.id)) {
      Mark copy;
      copy.drive_id = id;
      copy.event_id = m.event_id;
      copy.kind = m.kind;
      copy.marked_wall_ns = m.marked_wall_ns;
      if (!m.event_id) {
        const bool known = std::any_of(marks_there.begin(), marks_there.end(), [&](const Mark& t) {
          return !t.event_id && t.event == m.event && t.start_running_ns == m.start_running_ns &&
                 t.end_running_ns == m.end_running_ns;
        });
        if (known) continue;
        copy.event = m.event;
        copy.start_running_ns = m.start_running_ns;
        copy.end_running_ns = m.end_running_ns;
      }
      into.putMark(copy);
    }
  }
  return result;
}

}  // namespace ppd::diary
