// ppd-train: teaches the event recogniser (docs/events.md).
//
// Add an event, or more examples of a known one, from labelled intervals:
//   ppd-train --model my-model.json labels.json
// where labels.json is a JSON list of
//   {"trajectories": "drive.jsonl", "event": "harsh-left-turn", "start": 12.3, "end": 15.0}
//   {"scenario": "turn-left", "seed": 4, "event": "harsh-left-turn", "start": 5.1, "end": 8.0}
//   {"trajectories": "metas.jsonl", "ground-truth": "drive.json"}
//   {"trajectories": "drive.jsonl", "not-event": "overtake", "start": 40.0, "end": 46.0}
// (trajectories: ppdmetadump records with ego motion and tracks; scenario: a
// library name or file, simulated with the noise model; ground-truth: every
// event of a simulated drive's ground truth, for trajectories recorded
// through the chain from that drive; times in seconds of the drive; relative
// paths from the labels file). Intervals of one source are one clip;
// everything in a clip that is not labelled is a negative.
// The model is updated in place (or written to --output); without --model,
// or with a --model that does not exist yet, the bundled default model is
// the start, and it is never written over unless --output names it.
//
// Build a model from the scenario library (how models/events-default.json is made):
//   ppd-train --library scenarios --output models/events-default.json
#include "ppd/events/evaluation.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/events/trajectories.hpp"
#include "ppd/sim/scenario.hpp"
#include "ppd/vocabulary.hpp"
#include "ppd/file.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace ppd;
using namespace ppd::ev;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kLibraryEvents = {
    ppd::event_type::kLongStopping,         ppd::event_type::kOvertake,
    ppd::event_type::kOvertaken,            ppd::event_type::kSuddenAcceleration,
    ppd::event_type::kSuddenStopPedestrian, ppd::event_type::kSuddenStopVehicle,
    ppd::event_type::kCutIn,                ppd::event_type::kTailgating,
    ppd::event_type::kNearCollision};

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "ppd-train: %s\n", msg.c_str());
  std::exit(1);
}

void usage() {
  std::fprintf(stderr,
               "usage: ppd-train [--model FILE] [--output FILE] [--fps HZ] [--no-noise] LABELS.json\n"
               "       ppd-train --library DIR --output FILE [--occurrences N] [--subevent-clips N] [--seed N]\n");
  std::exit(2);
}

std::string defaultModel() {
  for (const char* dir : {PPD_MODEL_SOURCE_DIR, PPD_MODEL_INSTALL_DIR}) {
    const fs::path p = fs::path(dir) / "events-default.json";
    if (fs::exists(p)) return p.string();
  }
  fail("the bundled events model (events-default.json) is missing: give --model FILE");
}

int fromLibrary(const std::string& dir, const std::string& output, int occurrences, int sub_clips, uint64_t seed,
                double fps, const NoiseModel& noise) {
  const std::vector<std::string> files = sim::libraryScenarios({dir});
  if (files.empty()) fail("no scenarios in " + dir);
  SubEventModel sub;
  for (const std::string& f : files)
    for (int s = 0; s < sub_clips; s++) learnSubEvents(sub, observeScenario(f, 1001 + uint64_t(s), noise, fps));
  std::vector<Clip> clips;
  for (const std::string& f : files)
    for (int s = 1; s <= occurrences; s++) clips.push_back(toClip(sub, observeScenario(f, uint64_t(s), noise, fps)));
  sim::Random rng(seed);  // the examples arrive in a random but reproducible order
  for (std::size_t i = clips.size() - 1; i > 0; i--) std::swap(clips[i], clips[std::size_t(rng.below(int(i + 1)))]);
  const Model m = learnModel(sub, clips, kLibraryEvents, true);
  m.save(output);
  for (const EventModel& e : m.events)
    std::printf("%-24s anchor %-20s %3zu examples, %2zu nodes\n", e.name.c_str(),
                vocabulary()[std::size_t(e.anchor)].name.c_str(), e.tree.examples().size(), e.tree.nodes());
  std::printf("wrote %s (%zu clips of %zu scenarios)\n", output.c_str(), clips.size(), files.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model_path, output, labels_path, library;
  int occurrences = 10, sub_clips = 10;
  uint64_t seed = 1;
  double fps = 10;
  NoiseModel noise;
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage();
      return argv[++i];
    };
    if (a == "--model") model_path = value();
    else if (a == "--output") output = value();
    else if (a == "--library") library = value();
    else if (a == "--occurrences") occurrences = std::atoi(value().c_str());
    else if (a == "--subevent-clips") sub_clips = std::atoi(value().c_str());
    else if (a == "--seed") seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--fps") fps = std::atof(value().c_str());
    else if (a == "--no-noise") noise.enabled = false;
    else if (a == "--help" || a == "-h") usage();
    else if (!a.empty() && a[0] == '-') usage();
    else if (labels_path.empty()) labels_path = a;
    else usage();
  }
  if (!(fps > 0)) usage();
  try {
    if (!library.empty()) {
      if (output.empty() || occurrences < 1 || sub_clips < 1) usage();
      return fromLibrary(library, output, occurrences, sub_clips, seed, fps, noise);
    }
    if (labels_path.empty()) usage();
    // The bundled model is a start, never written over unless asked by name
    // (--output); a --model that does not exist yet is a new model that
    // starts from it.
    if (model_path.empty() && output.empty())
      fail("say where the taught model goes: --output FILE, or --model FILE to update (or start) your own; "
           "the bundled model is not written over");
    std::string start_path = model_path;
    if (model_path.empty() || !fs::exists(model_path)) {
      start_path = defaultModel();
      if (!model_path.empty()) std::printf("%s is new: starting it from the bundled model\n", model_path.c_str());
    }
    if (output.empty()) output = model_path;
    Model model = Model::load(start_path);

    const std::optional<std::string> text = ppd::readFile(labels_path);
    if (!text) fail("cannot read " + labels_path);
    Json labels;
    try {
      labels = Json::parse(*text);
    } catch (const JsonError& e) {
      fail(labels_path + ": not JSON (" + e.what() + ")");
    }
    if (!labels.isArray() || labels.size() == 0) fail(labels_path + ": not a non-empty JSON list of labelled intervals");
    const fs::path base = fs::path(labels_path).parent_path();
    auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (base / p).string(); };

    // Group the intervals by source: one clip each.
    std::vector<std::string> order;
    std::map<std::string, Clip> clips;
    std::map<std::string, std::vector<FrameObs>> frames;
    std::vector<std::string> events;
    std::vector<std::string> not_events;  // this entry's
    for (std::size_t i = 0; i < labels.size(); i++) {
      const Json& l = labels.asArray()[i];
      const std::string where = labels_path + ": entry " + std::to_string(i) + ": ";
      if (!l.isObject()) fail(where + "not an object");
      // The intervals of this entry: one, or a ground truth's every event.
      std::vector<LabelledInterval> given;
      const Json* gt = l.find("ground-truth");
      if (gt) {
        if (!gt->isString()) fail(where + "\"ground-truth\" is a file name");
        if (!l.find("trajectories")) fail(where + "\"ground-truth\" needs \"trajectories\" recorded from that drive");
        given = readGroundTruthEvents(resolve(gt->asString()));
        if (given.empty()) fail(where + gt->asString() + " has no events");
      } else if (const Json* no = l.find("not-event")) {
        // Nothing to label: the clip is taught with the event, and the
        // candidate there is one of its negatives.
        const Json* s = l.find("start");
        const Json* e = l.find("end");
        if (!no->isString() || no->asString().empty()) fail(where + "\"not-event\" is an event's name");
        if (l.find("event")) fail(where + "an entry is \"event\" or \"not-event\", not both");
        if (!s || !s->isNumber() || !e || !e->isNumber() || !(e->asNumber() > s->asNumber()))
          fail(where + "needs \"start\" and \"end\", seconds, start before end");
        not_events.push_back(no->asString());
      } else {
        const Json* ev = l.find("event");
        const Json* s = l.find("start");
        const Json* e = l.find("end");
        if (!ev || !ev->isString() || ev->asString().empty()) fail(where + "needs \"event\", a name");
        if (!s || !s->isNumber() || !e || !e->isNumber() || !(e->asNumber() > s->asNumber()))
          fail(where + "needs \"start\" and \"end\", seconds, start before end");
        given.push_back({ev->asString(), s->asNumber(), e->asNumber()});
      }
      std::string key;
      if (const Json* t = l.find("trajectories"); t && t->isString()) {
        key = "trajectories:" + resolve(t->asString());
        if (!frames.count(key)) frames[key] = readTrajectories(resolve(t->asString()));
      } else if (const Json* sc = l.find("scenario"); sc && sc->isString()) {
        const Json* sd = l.find("seed");
        const uint64_t sv = sd && sd->isNumber() ? uint64_t(sd->asNumber()) : 1;
        std::string file = sim::findScenario(sc->asString(), {base.string(), PPD_SCENARIO_SOURCE_DIR,
                                                               PPD_SCENARIO_INSTALL_DIR});
        if (file.empty()) fail(where + "no scenario \"" + sc->asString() + "\"");
        key = "scenario:" + fs::path(file).stem().string() + "#" + std::to_string(sv);
        if (!frames.count(key)) frames[key] = observeScenario(file, sv, noise, fps).frames;
      } else if (l.find("video")) {
        fail(where + "video is not read here: record its trajectories through the chain "
                     "(ppdodometry ! ppddetect ! ppdtrack ! ppdmetadump) and give \"trajectories\"");
      } else {
        fail(where + "needs \"trajectories\" (a ppdmetadump file) or \"scenario\"");
      }
      if (!clips.count(key)) {
        order.push_back(key);
        clips[key].id = key;
      }
      for (const LabelledInterval& g : given) {
        clips[key].labels.push_back(g);
        if (std::find(events.begin(), events.end(), g.event) == events.end()) events.push_back(g.event);
      }
      for (const std::string& n : not_events)
        if (std::find(events.begin(), events.end(), n) == events.end()) events.push_back(n);
      not_events.clear();
    }
    std::vector<Clip> list;
    for (const std::string& k : order) {
      Clip c = clips[k];
      c.intervals = detectSubEvents(model.subevents, frames[k]);
      list.push_back(std::move(c));
    }
    for (const std::string& e : events) {
      const bool known = model.find(e) != nullptr;
      const bool positive = std::any_of(list.begin(), list.end(), [&](const Clip& c) {
        return std::any_of(c.labels.begin(), c.labels.end(), [&](const LabelledInterval& l) { return l.event == e; });
      });
      if (!known && !positive) {
        // Only negatives of an event the model does not have: nothing to grow a tree from.
        std::printf("skip: %-24s only false alarms, and the model has no such event\n", e.c_str());
        continue;
      }
      auto positives = [](const EventModel* m) {
        std::size_t n = 0;
        if (m)
          for (const Example& x : m->tree.examples()) n += x.positive;
        return n;
      };
      const std::size_t before = known ? model.find(e)->tree.examples().size() : 0;
      const std::size_t positive_before = positives(model.find(e));
      teach(model, e, list);
      const EventModel* em = model.find(e);
      const std::size_t taught_positive = positives(em) - positive_before;
      std::printf("%s %-24s anchor %-20s %3zu examples (+%zu: %zu positive, %zu negative), %2zu nodes\n",
                  known ? "more:" : "new: ", e.c_str(), vocabulary()[std::size_t(em->anchor)].name.c_str(),
                  em->tree.examples().size(), em->tree.examples().size() - before, taught_positive,
                  em->tree.examples().size() - before - taught_positive, em->tree.nodes());
    }
    model.save(output);
    std::printf("wrote %s\n", output.c_str());
  } catch (const ModelError& e) {
    fail(e.what());
  } catch (const std::exception& e) {
    fail(e.what());
  }
  return 0;
}
