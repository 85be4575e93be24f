// Driving events from sub-events: the model (sub-event classifiers, one STR
// tree per event, the clips it learned from), learning an event from labelled
// intervals, and the online recogniser the ppdevents element runs.
//
// Candidates: an event is anchored on one sub-event type (learned: the one
// whose intervals best match the labelled intervals). Every interval of that
// type is a candidate; its example is the sub-event intervals around it, as
// known `after` seconds past its end, and the tree decides whether it is the
// event. The reported interval is the anchor's, shifted by the mean offsets
// learned from the labels.
#pragma once

#include "ppd/events/definitions.hpp"
#include "ppd/events/str_tree.hpp"
#include "ppd/events/subevents.hpp"
#include "ppd/json.hpp"

#include <deque>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::ev {

// A model file that cannot be used.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ContextSettings {
  // s of sub-events before the anchor that examples hold. Long enough for a
  // cause (a lead car, a pedestrian) to be seen before the stop it causes,
  // short enough that the previous manoeuvre (the pull-away after an earlier
  // stop) is not evidence: 10 s taught trees such relations from drives of one
  // chapter order (docs/events.md).
  double before = 8.0;
  double after = 0.5;     // s after the anchor's end before deciding
  double lookback = 60.0; // s: nothing older than this is kept
  // s: a detection of an event starting this soon after the end of one
  // already reported, with an actor in common (or neither with one),
  // continues it: a tracker losing its car for a moment, or a stop with a
  // short creep, must not split one event in two.
  double join = 1.0;
};

struct LabelledInterval {
  std::string event;
  double start = 0, end = 0;
};

// A training clip as the learner sees it: its detected sub-events and labels.
// A clip is evidence only for the events labelled in it (or taught from it):
// what is not labelled there is a negative of those, and unknown for others.
struct Clip {
  std::string id;
  std::vector<SubEventInterval> intervals;
  std::vector<LabelledInterval> labels;
  // Its frames, for the checks at report time (empty when not known).
  WorldHistory world;
};

struct EventModel {
  std::string name;
  int anchor = 0;           // vocabulary index
  double threshold = 0.5;   // P(event | video) to report (probabilistic version)
  double start_offset = 0, end_offset = 0;  // s, label minus anchor, averaged
  int offset_count = 0;     // labels the offsets average
  // The per-track sub-event that names the actor and the cause when the
  // anchor is the ego's own (learned: the one most often beside the anchor in
  // the positives); -1 for none.
  int actor_subevent = -1;
  StrTree tree;
};

struct Model {
  static constexpr int kVersion = 1;
  SubEventModel subevents;
  ContextSettings context;
  TreeSettings tree;
  std::vector<EventModel> events;

  const EventModel* find(const std::string& name) const;
  Json toJson() const;
  // Throws ModelError naming what is wrong.
  static Model fromJson(const Json& j);
  static Model load(const std::string& path);
  void save(const std::string& path) const;
};

// The example of candidate `anchor` from all of a clip's intervals: those
// starting by the decision time (anchor end + after) and ending within
// `before` of its start (and the look-back of the decision), ends cut at the
// decision time. The online recogniser builds exactly this.
Example contextOf(const std::vector<SubEventInterval>& all, const SubEventInterval& anchor,
                  const ContextSettings& c);

// The candidates of an event in a clip, positive when the anchor matches one of
// the clip's labels of that event (IoU >= 0.5).
std::vector<Example> examplesOf(const Clip& clip, const std::string& event, int anchor,
                                const ContextSettings& c);

// The sub-event type whose intervals match the labels of `event` best, of
// those that end at most `max_end_delay` seconds after the labels on average:
// an event is reported 1.25 s after its anchor ends, and must be within 2 s
// of its own end.
int chooseAnchor(const std::vector<const Clip*>& clips, const std::string& event, double max_end_delay = 0.7);

// Learns `event` from clips, its labels positive and every other candidate in
// them negative (new event: anchor chosen; known event: more examples added by
// ITI). Examples are added in the clips' order; `incremental` false grows a
// new event's tree in one batch instead (the same tree, faster). Other events
// are left as they are.
void teach(Model& model, const std::string& event, const std::vector<Clip>& clips,
           bool incremental = true);

// A recognised event with its context (paper Figure 1).
struct Detection {
  uint64_t id = 0;  // the recogniser's; a later report with the same id updates the event
  std::string event;
  double start = 0, end = 0;
  double confidence = 0;      // P(event | video)
  bool deterministic = false; // what the hard tree says
  std::vector<uint64_t> actors;
  ObjectClass cause = ObjectClass::None;
  double mean_speed = 0, distance = 0;
  double start_x = 0, start_z = 0, end_x = 0, end_z = 0;
  double stop_distance = 0, peak_deceleration = 0;
  double decided_at = 0;  // s: when it was recognised
};

// The ego motion the recogniser remembers, for the events' context.
class EgoHistory {
 public:
  void push(const FrameObs& f);
  void forget(double before);
  void fill(Detection& d) const;

 private:
  struct Sample { double t, x, z, speed, accel, distance; };
  std::deque<Sample> s_;
};

// Scores one candidate against one event: the deterministic and probabilistic
// answers, interval and actors (context is filled by EgoHistory).
Detection score(const EventModel& ev, const Example& ex);

// A detection the checks kept from being reported (or from updating its
// event), and why.
struct Rejection {
  std::string event;
  double start = 0, end = 0;
  double confidence = 0;
  DefinitionFailure why = DefinitionFailure::Holds;
  std::vector<uint64_t> actors;  // the detection's tracks (the first is the one checked)
};

// What the online recogniser reports, offline: in the order they are decided,
// a detection continuing an earlier one of its event (ContextSettings::join)
// is merged into it, one overlapping an earlier one is dropped. Ids are given
// from 1 in that order. With `world` (the clip's frames), what would be
// reported — a new event, or an event lengthened — must pass
// checkDefinition() as online, else it is not (and goes to `rejected`).
std::vector<Detection> suppress(std::vector<Detection> d, double join = ContextSettings().join,
                                const WorldHistory* world = nullptr,
                                const DefinitionSettings& definitions = DefinitionSettings(),
                                std::vector<Rejection>* rejected = nullptr);

// The events of a stream of reports: the last report of each id, in the order
// the ids first appeared.
std::vector<Detection> latestReports(std::vector<Detection> reports);

struct RecogniserOptions {
  bool probabilistic = true;
  double threshold = -1;     // < 0: each event's own
  double lookback = -1;      // < 0: the model's
  // Report only what satisfies its definition (definitions.hpp); false
  // reports what the trees say, as before the checks existed.
  bool check_definitions = true;
  DefinitionSettings definitions;
};

// Online: frames in order; returns the events recognised at each frame. An
// event is reported `after` + the sub-event gap + half a window after its
// anchor ends (1.45 s with the defaults), and reported again, with the same
// id and its interval and context updated, when a later detection continues
// it (ContextSettings::join).
class Recogniser {
 public:
  explicit Recogniser(const Model& model, RecogniserOptions options = {});
  std::vector<Detection> push(const FrameObs& f);
  std::vector<Detection> finish();
  // A scene cut after the last frame pushed (the picture jumped to another
  // shot): what is going on ends with that frame and is decided now; the
  // frames after it start afresh, and no later detection continues or
  // overlaps one before. Ids go on from where they were.
  std::vector<Detection> cut();
  const Model& model() const { return model_; }
  // Detections the definitions turned down since the last call.
  std::vector<Rejection> takeRejections();

 private:
  std::vector<Detection> decide(bool all);
  Model model_;
  RecogniserOptions opt_;
  ContextSettings ctx_;
  SubEventDetector detector_;
  EgoHistory ego_;
  WorldHistory world_;
  std::vector<Rejection> rejections_;
  std::vector<SubEventInterval> closed_;   // within the look-back
  std::vector<SubEventInterval> pending_;  // anchors awaiting their decision
  std::vector<Detection> reported_;        // for suppression, within the look-back
  std::vector<uint8_t> is_anchor_;
  double now_ = 0;
  uint64_t next_id_ = 1;
  double last_t_ = 0;  // the latest frame's time
  // The shot detections are kept within (cut()): s.
  double shot_start_ = -std::numeric_limits<double>::infinity();
  double shot_end_ = std::numeric_limits<double>::infinity();
  bool new_shot_ = false;  // cut() came: the next frame starts the shot
};

// Offline, over a whole clip: what Recogniser reports (without suppression
// against earlier reports); candidates of every event with their scores.
std::vector<Detection> candidates(const Model& model, const std::vector<SubEventInterval>& intervals,
                                  const EgoHistory* ego);

}  // namespace ppd::ev
