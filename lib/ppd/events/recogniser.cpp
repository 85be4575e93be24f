#include "ppd/events/recogniser.hpp"
#include "ppd/file.hpp"

#include "json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace ppd::ev {

namespace {

using fields::need;
using fields::number;
using fields::text;

bool sameInterval(const SubEventInterval& a, const SubEventInterval& b) {
  return a.type == b.type && a.actor == b.actor && a.start == b.start && a.end == b.end;
}
bool overlap(const Detection& a, const Detection& b) { return a.start <= b.end && b.start <= a.end; }

bool shareAnActor(const Detection& a, const Detection& b) {
  if (a.actors.empty() && b.actors.empty()) return true;
  for (uint64_t x : a.actors)
    if (std::find(b.actors.begin(), b.actors.end(), x) != b.actors.end()) return true;
  return false;
}

enum class Placement { New, Dropped, Continued, Rejected };

// The checks at report time, when the frames are known.
struct ReportCheck {
  const WorldHistory* world = nullptr;
  const DefinitionSettings* definitions = nullptr;
  DefinitionFailure why = DefinitionFailure::Holds;  // of the last Rejected
};

// Where a newly decided detection goes among the reported ones: merged into
// the one of its event it continues (`*which` set), dropped when it overlaps
// one without continuing it, or new. With a check, what would be reported
// (the new detection, or the event it lengthens) must satisfy its definition,
// clamped to the frames seen, else it is Rejected and nothing changes. The
// one place both the online recogniser and the offline `suppress` decide this.
Placement place(std::vector<Detection>& reported, Detection& d, double join, std::size_t* which,
                ReportCheck* check) {
  for (std::size_t i = 0; i < reported.size(); i++) {
    Detection& r = reported[i];
    if (r.event != d.event || d.start < r.start || d.start > r.end + join || !shareAnActor(r, d)) continue;
    if (d.end <= r.end) return Placement::Dropped;  // nothing new
    Detection merged = r;
    merged.end = d.end;
    merged.confidence = std::max(r.confidence, d.confidence);
    merged.deterministic = r.deterministic || d.deterministic;
    for (uint64_t a : d.actors)
      if (merged.actors.size() < 4 && std::find(merged.actors.begin(), merged.actors.end(), a) == merged.actors.end())
        merged.actors.push_back(a);
    if (merged.cause == ObjectClass::None) merged.cause = d.cause;
    merged.decided_at = d.decided_at;
    if (check && check->world) {
      check->why = checkDefinition(merged, *check->world, *check->definitions);
      if (check->why != DefinitionFailure::Holds) return Placement::Rejected;
      if (merged.end <= r.end) return Placement::Dropped;  // clamped: nothing new
    }
    r = std::move(merged);
    *which = i;
    return Placement::Continued;
  }
  for (const Detection& r : reported)
    if (r.event == d.event && overlap(r, d)) return Placement::Dropped;
  if (check && check->world) {
    check->why = checkDefinition(d, *check->world, *check->definitions);
    if (check->why != DefinitionFailure::Holds) return Placement::Rejected;
  }
  return Placement::New;
}

}  // namespace

const EventModel* Model::find(const std::string& name) const {
  for (const EventModel& e : events)
    if (e.name == name) return &e;
  return nullptr;
}

Json Model::toJson() const {
  Json j = Json::object();
  j["format"] = Json("ppd-events-model");
  j["version"] = Json(kVersion);
  j["subevents"] = subevents.toJson();
  Json c = Json::object();
  c["before"] = Json(context.before);
  c["after"] = Json(context.after);
  c["lookback"] = Json(context.lookback);
  c["join"] = Json(context.join);
  j["context"] = std::move(c);
  Json t = Json::object();
  t["tolerance"] = Json(tree.tolerance);
  t["interval_scale"] = Json(tree.interval_scale);
  j["tree"] = std::move(t);
  Json ev = Json::array();
  for (const EventModel& e : events) {
    Json o = Json::object();
    o["name"] = Json(e.name);
    o["anchor"] = Json(vocabulary()[std::size_t(e.anchor)].name);
    o["threshold"] = Json(e.threshold);
    o["start_offset"] = Json(e.start_offset);
    o["end_offset"] = Json(e.end_offset);
    o["offset_count"] = Json(e.offset_count);
    o["actor_subevent"] = e.actor_subevent >= 0 ? Json(vocabulary()[std::size_t(e.actor_subevent)].name) : Json();
    o["tree"] = e.tree.toJson();
    ev.push(std::move(o));
  }
  j["events"] = std::move(ev);
  return j;
}

namespace {

Model readModel(const Json& j) {
  if (!j.isObject()) throw ModelError("not a JSON object");
  const Json* fmt = j.find("format");
  if (!fmt || !fmt->isString() || fmt->asString() != "ppd-events-model")
    throw ModelError("not a ppd events model (\"format\" is not \"ppd-events-model\")");
  const double version = number(j, "version", 0, 1e9);
  if (version != Model::kVersion)
    throw ModelError("model version " + std::to_string(int(version)) + " (this build reads version " +
                     std::to_string(Model::kVersion) + ")");
  Model m;
  try {
    m.subevents = SubEventModel::fromJson(need(j, "subevents"));
  } catch (const ModelError&) {
    throw;
  } catch (const std::exception& e) {
    throw ModelError(std::string("subevents: ") + e.what());
  }
  const Json& c = need(j, "context");
  m.context.before = number(c, "before", 0, 3600);
  m.context.after = number(c, "after", 0, 60);
  m.context.lookback = number(c, "lookback", 1, 86400);
  // Models written before joining existed: the default.
  m.context.join = c.find("join") ? number(c, "join", 0, 60) : ContextSettings().join;
  const Json& t = need(j, "tree");
  m.tree.tolerance = number(t, "tolerance", 0, 60);
  m.tree.interval_scale = number(t, "interval_scale", 1e-3, 60);
  const Json& ev = need(j, "events");
  if (!ev.isArray()) throw ModelError("\"events\" is not an array");
  for (const Json& o : ev.asArray()) {
    EventModel e;
    e.name = text(o, "name");
    if (e.name.empty()) throw ModelError("an event has an empty name");
    try {
      e.anchor = subEventIndex(text(o, "anchor"));
      if (e.anchor < 0) throw ModelError("unknown anchor sub-event \"" + text(o, "anchor") + "\"");
      e.threshold = number(o, "threshold", 0, 1);
      e.start_offset = number(o, "start_offset", -3600, 3600);
      e.end_offset = number(o, "end_offset", -3600, 3600);
      e.offset_count = int(number(o, "offset_count", 0, 1e9));
      const Json& as = need(o, "actor_subevent");
      if (!as.isNull()) {
        e.actor_subevent = as.isString() ? subEventIndex(as.asString()) : -1;
        if (e.actor_subevent < 0 || !vocabulary()[std::size_t(e.actor_subevent)].per_track)
          throw ModelError("\"actor_subevent\" is not a per-track sub-event");
      }
      e.tree = StrTree::fromJson(need(o, "tree"), m.tree);
    } catch (const ModelError& x) {
      throw ModelError("event \"" + e.name + "\": " + x.what());
    } catch (const std::exception& x) {
      throw ModelError("event \"" + e.name + "\": " + x.what());
    }
    m.events.push_back(std::move(e));
  }
  return m;
}

}  // namespace

Model Model::fromJson(const Json& j) {
  try {
    return readModel(j);
  } catch (const ModelError&) {
    throw;
  } catch (const std::exception& e) {
    throw ModelError(e.what());
  }
}

Model Model::load(const std::string& path) {
  const std::optional<std::string> text = readFile(path);
  if (!text) throw ModelError("cannot read " + path);
  Json j;
  try {
    j = Json::parse(*text);
  } catch (const JsonError& e) {
    throw ModelError(path + ": not JSON (" + e.what() + ")");
  }
  try {
    return fromJson(j);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

void Model::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw ModelError("cannot write " + tmp);
    out << toJson().dump() << "\n";
    if (!out) throw ModelError("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ModelError("cannot replace " + path);
}

// ---------------------------------------------------------------------------

Example contextOf(const std::vector<SubEventInterval>& all, const SubEventInterval& anchor,
                  const ContextSettings& c) {
  Example e;
  e.anchor = anchor;
  const double decision = anchor.end + c.after;
  for (const SubEventInterval& s : all) {
    if (sameInterval(s, anchor) || s.start > decision) continue;
    if (s.end < anchor.start - c.before || s.end < decision - c.lookback) continue;
    SubEventInterval x = s;
    x.end = std::min(x.end, decision);
    e.context.push_back(x);
  }
  return e;
}

namespace {

Interval shifted(const EventModel& ev, const SubEventInterval& a) {
  Interval i{a.start + ev.start_offset, a.end + ev.end_offset};
  if (i.end < i.start) i.end = i.start = 0.5 * (i.start + i.end);
  return i;
}

std::vector<Example> candidatesOf(const Clip& clip, const EventModel& ev, const ContextSettings& c) {
  std::vector<Example> out;
  for (const SubEventInterval& a : clip.intervals) {
    if (a.type != ev.anchor) continue;
    Example x = contextOf(clip.intervals, a, c);
    const Interval d = shifted(ev, a);
    for (const LabelledInterval& l : clip.labels)
      if (l.event == ev.name && iou(d, {l.start, l.end}) >= 0.5) x.positive = true;
    out.push_back(std::move(x));
  }
  return out;
}

}  // namespace

std::vector<Example> examplesOf(const Clip& clip, const std::string& event, int anchor,
                                const ContextSettings& c) {
  EventModel ev;
  ev.name = event;
  ev.anchor = anchor;
  return candidatesOf(clip, ev, c);
}

int chooseAnchor(const std::vector<const Clip*>& clips, const std::string& event, double max_end_delay) {
  int best = 0;
  double best_score = -1;
  for (int k = 0; k < int(vocabulary().size()); k++) {
    // Labels matched at IoU >= 0.5 count most; mean best IoU breaks ties.
    double matched = 0, sum = 0, delay = 0;
    int labels = 0, found = 0;
    for (const Clip* c : clips)
      for (const LabelledInterval& l : c->labels) {
        if (l.event != event) continue;
        labels++;
        double b = 0;
        const SubEventInterval* at = nullptr;
        for (const SubEventInterval& s : c->intervals)
          if (s.type == k && iou(s.interval(), {l.start, l.end}) > b) {
            b = iou(s.interval(), {l.start, l.end});
            at = &s;
          }
        matched += b >= 0.5;
        sum += b;
        if (at) {
          delay += at->end - l.end;
          found++;
        }
      }
    if (found && delay / found > max_end_delay) continue;  // it would be reported too late
    const double score = labels ? matched + sum / labels : 0;
    if (score > best_score) {
      best_score = score;
      best = k;
    }
  }
  return best;
}

void teach(Model& model, const std::string& event, const std::vector<Clip>& clips, bool incremental) {
  EventModel* ev = nullptr;
  for (EventModel& e : model.events)
    if (e.name == event) ev = &e;
  const bool fresh = !ev;
  if (fresh) {
    std::vector<const Clip*> p;
    for (const Clip& c : clips) p.push_back(&c);
    EventModel e;
    e.name = event;
    e.anchor = chooseAnchor(p, event);
    e.tree = StrTree(model.tree);
    model.events.push_back(std::move(e));
    ev = &model.events.back();
  }
  // The interval offsets: running means over the labels' best-matching anchors.
  for (const Clip& c : clips)
    for (const LabelledInterval& l : c.labels) {
      if (l.event != event) continue;
      const SubEventInterval* best = nullptr;
      double b = 0;
      for (const SubEventInterval& s : c.intervals)
        if (s.type == ev->anchor && iou(s.interval(), {l.start, l.end}) > b) {
          b = iou(s.interval(), {l.start, l.end});
          best = &s;
        }
      if (!best) continue;
      const int n = ++ev->offset_count;
      ev->start_offset += (l.start - best->start - ev->start_offset) / n;
      ev->end_offset += (l.end - best->end - ev->end_offset) / n;
    }
  std::vector<Example> examples;
  for (const Clip& c : clips)
    for (Example& x : candidatesOf(c, *ev, model.context)) examples.push_back(std::move(x));
  if (fresh && !incremental) {
    ev->tree = StrTree::batch(std::move(examples), model.tree);
  } else {
    for (Example& x : examples) ev->tree.add(std::move(x));
  }
  ev->actor_subevent = -1;
  if (!vocabulary()[std::size_t(ev->anchor)].per_track) {
    // The track sub-event seen beside the anchor in most positives names the actor.
    std::vector<int> beside(vocabulary().size(), 0);
    int positives = 0;
    for (const Example& x : ev->tree.examples()) {
      if (!x.positive) continue;
      positives++;
      std::vector<uint8_t> seen(vocabulary().size(), 0);
      for (const SubEventInterval& s : x.context)
        if (s.actor && s.start <= x.anchor.end + 1.0 && s.end >= x.anchor.start - 1.0) seen[std::size_t(s.type)] = 1;
      for (std::size_t k = 0; k < seen.size(); k++) beside[k] += seen[k];
    }
    int best = 0;
    for (std::size_t k = 0; k < beside.size(); k++)
      if (beside[k] > best && 10 * beside[k] >= 6 * positives) {
        best = beside[k];
        ev->actor_subevent = int(k);
      }
  }
}

// ---------------------------------------------------------------------------

void EgoHistory::push(const FrameObs& f) {
  double dist = 0;
  if (!s_.empty()) dist = s_.back().distance + 0.5 * (s_.back().speed + f.speed) * std::max(0.0, f.t - s_.back().t);
  s_.push_back({f.t, f.x, f.z, f.speed, f.accel, dist});
}

void EgoHistory::forget(double before) {
  while (s_.size() > 1 && s_.front().t < before) s_.pop_front();
}

void EgoHistory::fill(Detection& d) const {
  if (s_.empty()) return;
  auto at = [&](double t) {
    auto it = std::lower_bound(s_.begin(), s_.end(), t, [](const Sample& s, double v) { return s.t < v; });
    if (it == s_.end()) --it;
    return it;
  };
  auto a = at(d.start), b = at(d.end);
  double sum = 0, min_accel = 0;
  int n = 0;
  for (auto it = a;; ++it) {
    sum += it->speed;
    min_accel = std::min(min_accel, it->accel);
    n++;
    if (it == b) break;
  }
  d.mean_speed = sum / n;
  d.distance = b->distance - a->distance;
  d.start_x = a->x;
  d.start_z = a->z;
  d.end_x = b->x;
  d.end_z = b->z;
  d.peak_deceleration = -min_accel;
  // A stop: the ego comes to a standstill (docs/events.md's stop speed) by a
  // second after the interval; the distance is from its start to there.
  d.stop_distance = 0;
  for (auto it = a; it != s_.end() && it->t <= d.end + 1.0; ++it)
    if (it->speed < 0.5) {
      d.stop_distance = it->distance - a->distance;
      break;
    }
}

Detection score(const EventModel& ev, const Example& ex) {
  Detection d;
  d.event = ev.name;
  const Interval i = shifted(ev, ex.anchor);
  d.start = i.start;
  d.end = i.end;
  std::vector<const SubEventInterval*> used;
  d.deterministic = ev.tree.decide(ex, &used);
  d.confidence = ev.tree.probability(ex);
  auto addActor = [&](const SubEventInterval& s) {
    if (!s.actor || d.actors.size() >= 4) return;
    if (std::find(d.actors.begin(), d.actors.end(), s.actor) != d.actors.end()) return;
    d.actors.push_back(s.actor);
    if (d.cause == ObjectClass::None) d.cause = s.actor_class;
  };
  addActor(ex.anchor);
  if (ev.actor_subevent >= 0) {
    // The track of that sub-event overlapping the anchor most (or nearest it).
    const SubEventInterval* best = nullptr;
    double best_v = -1e300;
    for (const SubEventInterval& s : ex.context) {
      if (s.type != ev.actor_subevent) continue;
      const double v = std::min(s.end, ex.anchor.end) - std::max(s.start, ex.anchor.start);
      if (v > best_v) {
        best_v = v;
        best = &s;
      }
    }
    if (best) addActor(*best);
  }
  for (const SubEventInterval* s : used) addActor(*s);
  return d;
}

std::vector<Detection> suppress(std::vector<Detection> d, double join, const WorldHistory* world,
                                const DefinitionSettings& definitions, std::vector<Rejection>* rejected) {
  std::stable_sort(d.begin(), d.end(), [](const Detection& a, const Detection& b) { return a.decided_at < b.decided_at; });
  std::vector<Detection> kept;
  ReportCheck check{world, &definitions};
  for (Detection& x : d) {
    std::size_t which = 0;
    const Placement p = place(kept, x, join, &which, &check);
    if (p == Placement::Rejected && rejected) rejected->push_back({x.event, x.start, x.end, x.confidence, check.why, x.actors});
    if (p != Placement::New) continue;
    x.id = kept.size() + 1;
    kept.push_back(std::move(x));
  }
  return kept;
}

std::vector<Detection> latestReports(std::vector<Detection> reports) {
  std::vector<Detection> out;
  std::map<uint64_t, std::size_t> slot;  // id -> index in out
  for (Detection& d : reports) {
    const auto [it, fresh] = slot.emplace(d.id, out.size());
    if (fresh) out.push_back(std::move(d));
    else out[it->second] = std::move(d);
  }
  return out;
}

std::vector<Detection> candidates(const Model& model, const std::vector<SubEventInterval>& intervals,
                                  const EgoHistory* ego) {
  std::vector<Detection> out;
  for (const SubEventInterval& a : intervals)
    for (const EventModel& ev : model.events) {
      if (ev.anchor != a.type) continue;
      Detection d = score(ev, contextOf(intervals, a, model.context));
      d.decided_at = a.end + model.context.after;
      if (ego) ego->fill(d);
      out.push_back(std::move(d));
    }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.decided_at < b.decided_at; });
  return out;
}

// ---------------------------------------------------------------------------

Recogniser::Recogniser(const Model& model, RecogniserOptions options)
    : model_(model), opt_(options), ctx_(model.context), detector_(&model_.subevents) {
  if (opt_.lookback > 0) ctx_.lookback = opt_.lookback;
  model_.context = ctx_;
  is_anchor_.assign(vocabulary().size(), 0);
  for (const EventModel& e : model_.events) is_anchor_[std::size_t(e.anchor)] = 1;
}

std::vector<Detection> Recogniser::push(const FrameObs& f) {
  if (new_shot_) shot_start_ = f.t;  // the first frame after a cut
  new_shot_ = false;
  last_t_ = f.t;
  ego_.push(f);
  world_.push(f);
  detector_.push(f);
  now_ = detector_.now();
  for (SubEventInterval& s : detector_.takeClosed()) {
    if (is_anchor_[std::size_t(s.type)]) pending_.push_back(s);
    closed_.push_back(s);
  }
  // Keep a margin beyond the look-back: examples cut at the decision time
  // need what ended up to a look-back before it.
  const double horizon = now_ - ctx_.lookback - ctx_.after - 2 * model_.subevents.settings.gap - 1.0;
  closed_.erase(std::remove_if(closed_.begin(), closed_.end(), [&](const SubEventInterval& s) { return s.end < horizon; }),
                closed_.end());
  ego_.forget(horizon - 1.0);
  world_.forget(horizon - 1.0);
  reported_.erase(std::remove_if(reported_.begin(), reported_.end(), [&](const Detection& d) { return d.end < horizon; }),
                  reported_.end());
  return decide(false);
}

std::vector<Detection> Recogniser::finish() {
  detector_.finish();
  for (SubEventInterval& s : detector_.takeClosed()) {
    if (is_anchor_[std::size_t(s.type)]) pending_.push_back(s);
    closed_.push_back(s);
  }
  return decide(true);
}

std::vector<Detection> Recogniser::cut() {
  shot_end_ = last_t_;
  std::vector<Detection> out = finish();
  shot_end_ = std::numeric_limits<double>::infinity();
  // The next shot starts with the next frame, with nothing of this one.
  shot_start_ = std::numeric_limits<double>::infinity();
  new_shot_ = true;
  detector_ = SubEventDetector(&model_.subevents);
  ego_ = EgoHistory();
  world_ = WorldHistory();
  closed_.clear();
  pending_.clear();
  reported_.clear();
  return out;
}

std::vector<Rejection> Recogniser::takeRejections() {
  std::vector<Rejection> out;
  out.swap(rejections_);
  return out;
}

std::vector<Detection> Recogniser::decide(bool all) {
  std::vector<Detection> out;
  if (pending_.empty()) return out;
  // Every interval's part up to the decision time is final once the detector
  // is a gap past it: wait that long.
  const double wait = ctx_.after + model_.subevents.settings.gap;
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const SubEventInterval& a, const SubEventInterval& b) { return a.end < b.end; });
  std::vector<SubEventInterval> known;
  bool have_known = false;
  std::size_t done = 0;
  for (; done < pending_.size(); done++) {
    const SubEventInterval& a = pending_[done];
    if (!all && a.end + wait > now_) break;
    if (!have_known) {
      known = closed_;
      for (SubEventInterval& s : detector_.openIntervals()) known.push_back(s);
      have_known = true;
    }
    const Example ex = contextOf(known, a, ctx_);
    for (const EventModel& ev : model_.events) {
      if (ev.anchor != a.type) continue;
      Detection d = score(ev, ex);
      // Nothing spans a cut (cut()): the interval stays within its shot,
      // and one wholly in the other shot is not this shot's. (Any other
      // empty interval is the definition checks' to refuse.)
      const bool clipped = d.start < shot_start_ || d.end > shot_end_;
      d.start = std::max(d.start, shot_start_);
      d.end = std::min(d.end, shot_end_);
      if (clipped && !(d.end > d.start)) continue;
      const double thr = opt_.threshold >= 0 ? opt_.threshold : ev.threshold;
      if (!(opt_.probabilistic ? d.confidence >= thr : d.deterministic)) continue;
      d.decided_at = a.end + ctx_.after;
      std::size_t which = 0;
      ReportCheck check{opt_.check_definitions ? &world_ : nullptr, &opt_.definitions};
      switch (place(reported_, d, ctx_.join, &which, &check)) {
        case Placement::Dropped:
          break;
        case Placement::Rejected:
          rejections_.push_back({d.event, d.start, d.end, d.confidence, check.why, d.actors});
          break;
        case Placement::Continued:
          ego_.fill(reported_[which]);
          out.push_back(reported_[which]);
          break;
        case Placement::New:
          d.id = next_id_++;
          ego_.fill(d);
          reported_.push_back(d);
          out.push_back(std::move(d));
          break;
      }
    }
  }
  pending_.erase(pending_.begin(), pending_.begin() + long(done));
  return out;
}

}  // namespace ppd::ev
