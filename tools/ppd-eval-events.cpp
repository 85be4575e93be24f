// ppd-eval-events: the event recogniser by the paper's protocol (section 8.3)
// on simulated drives with the noise model of docs/events.md.
//
// For every library scenario, `--occurrences` clips (seeds 1..N); each round
// draws `--train` clips of every scenario at random to learn the trees (the
// negatives' scenarios too), and tests on the rest; `--rounds` rounds are
// averaged. The sub-event classifiers are learned once, from other seeds
// (1001..). Prints precision, recall and F1 per event and in total, for the
// probabilistic trees (each event's threshold) and the deterministic ones, a
// detection being correct at IoU >= 0.5 and, separately, at coverage of the
// label > 0.5; writes the probabilistic precision-recall curves as CSV and PNG.
// With --drive, scores a trained model (default: the bundled one) online over
// one long random drive instead. With --score, scores what ppdevents found in
// rendered drives (ppdmetadump records) against the drives' ground truth;
// with --replay as well, recognises the events again from the records'
// trajectories with --model (for trying a model without rendering again).
//
//   ppd-eval-events --rounds 50 --csv pr.csv --plot pr.png
//   ppd-eval-events --drive 3600 --drive-seed 1000
//   ppd-eval-events --score drive1.json metas1.jsonl [drive2.json metas2.jsonl ...]
#include "ppd/events/definitions.hpp"
#include "ppd/events/evaluation.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/events/trajectories.hpp"
#include "ppd/sim/scenario.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

using namespace ppd;
using namespace ppd::ev;

namespace {

const std::vector<std::string> kPaperEvents = {"long-stopping",         "overtake",
                                               "overtaken",             "sudden-acceleration",
                                               "sudden-stop-pedestrian", "sudden-stop-vehicle"};
const std::vector<std::string> kExtraEvents = {"cut-in", "tailgating", "near-collision"};

void usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-events [--scenarios DIR] [--occurrences N] [--train N] [--rounds N]\n"
               "       [--fps HZ] [--seed N] [--subevent-clips N] [--no-noise] [--noise-scale K] [--incremental]\n"
               "       [--csv FILE] [--plot FILE.png] [--events a,b,...] [--explain EVENT] [--no-checks]\n"
               "   or: ppd-eval-events --model FILE --drive SECONDS [--drive-seed N] [--fps HZ]\n"
               "   or: ppd-eval-events --score [--replay [--subevents]] [--list] [--model FILE] [--events a,b,...] DRIVE.json METAS.jsonl ...\n"
               "       (--subevents: also list the sub-event intervals the replay detected, to see why an event was missed;\n"
               "        --list: every label and detection of each drive with its best IoU)\n");
}

// Per-event and total precision, recall and F1 at IoU 0.5, one line each.
Counts printScores(const std::vector<std::string>& events, const std::vector<Detection>& found,
                   const std::vector<LabelledInterval>& labels) {
  std::printf("%-24s %6s %6s %6s %8s %8s %8s\n", "event", "labels", "found", "right", "P", "R", "F1");
  Counts all;
  for (const std::string& e : events) {
    std::vector<Detection> d;
    for (const Detection& x : found)
      if (x.event == e) d.push_back(x);
    std::vector<LabelledInterval> l;
    for (const LabelledInterval& x : labels)
      if (x.event == e) l.push_back(x);
    const Counts c = match(d, l, Overlap::IoU);
    all += c;
    if (l.empty() && d.empty()) continue;
    std::printf("%-24s %6zu %6zu %6d %8.3f %8.3f %8.3f\n", e.c_str(), l.size(), d.size(), c.tp, c.precision(),
                c.recall(), c.f1());
  }
  std::printf("%-24s %6d %6d %6d %8.3f %8.3f %8.3f\n", "total", all.tp + all.fn, all.tp + all.fp, all.tp,
              all.precision(), all.recall(), all.f1());
  return all;
}

// --no-checks: report what the trees say, without the definitions' checks at
// report time (docs/events.md), for measuring what the checks do.
bool g_checks = true;

// What the checks turned down, by event and reason: how many, and how many
// of those lay on a label of their event (IoU >= 0.5: true events lost).
struct RejectionTally {
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> counts;
  void add(const std::vector<Rejection>& rejected, const std::vector<LabelledInterval>& labels) {
    for (const Rejection& r : rejected) {
      bool on_label = false;
      for (const LabelledInterval& l : labels)
        on_label = on_label || (l.event == r.event && iou({r.start, r.end}, {l.start, l.end}) >= 0.5);
      auto& c = counts[{r.event, definitionFailureName(r.why)}];
      c.first++;
      c.second += on_label;
    }
  }
  void print(const char* title) const {
    std::printf("\n%s\n%-24s %-52s %8s %8s\n", title, "event", "failed check", "rejected", "on label");
    if (counts.empty()) std::printf("  (none)\n");
    for (const auto& [k, c] : counts)
      std::printf("%-24s %-52s %8d %8d\n", k.first.c_str(), k.second.c_str(), c.first, c.second);
  }
};

std::vector<Detection> recogniseAll(const Model& model, const std::vector<FrameObs>& frames, double* late = nullptr,
                                    std::vector<Rejection>* rejected = nullptr) {
  RecogniserOptions opt;
  opt.check_definitions = g_checks;
  Recogniser rec(model, opt);
  std::vector<Detection> found;
  auto keep = [&](std::vector<Rejection> r) {
    if (rejected) rejected->insert(rejected->end(), r.begin(), r.end());
  };
  for (const FrameObs& f : frames) {
    for (Detection& d : rec.push(f)) {
      if (late) *late = std::max(*late, f.t - d.end);
      found.push_back(std::move(d));
    }
    keep(rec.takeRejections());
  }
  for (Detection& d : rec.finish()) found.push_back(std::move(d));
  keep(rec.takeRejections());
  return latestReports(std::move(found));
}

// --score: drives and their records, pairwise. The matching is per drive
// (an interval of one drive never matches a label of another).
// The sub-event intervals of one drive's frames, in order of start.
void printSubEvents(const Model& model, const std::vector<FrameObs>& frames, const std::string& name) {
  SubEventDetector det(&model.subevents);
  std::vector<SubEventInterval> all;
  for (const FrameObs& f : frames) {
    det.push(f);
    for (SubEventInterval& i : det.takeClosed()) all.push_back(i);
  }
  det.finish();
  for (SubEventInterval& i : det.takeClosed()) all.push_back(i);
  std::stable_sort(all.begin(), all.end(), [](const SubEventInterval& a, const SubEventInterval& b) { return a.start < b.start; });
  std::printf("sub-events of %s:\n", name.c_str());
  for (const SubEventInterval& i : all)
    std::printf("  %8.2f %8.2f  %-22s track %-4ju %-10s P %.2f\n", i.start, i.end,
                vocabulary()[std::size_t(i.type)].name.c_str(), std::uintmax_t(i.actor), objectClassName(i.actor_class),
                i.confidence);
}

// --list: one drive's labels and detections in order of start, each with the
// best IoU it has with the other side of the same event (0 if none).
void printList(const std::string& name, const std::vector<LabelledInterval>& labels,
               const std::vector<Detection>& found) {
  struct Row { double start, end, best; std::string what; };
  std::vector<Row> rows;
  for (const LabelledInterval& l : labels) {
    double best = 0;
    for (const Detection& d : found)
      if (d.event == l.event) best = std::max(best, iou({l.start, l.end}, {d.start, d.end}));
    rows.push_back({l.start, l.end, best, "label     " + l.event});
  }
  for (const Detection& d : found) {
    double best = 0;
    for (const LabelledInterval& l : labels)
      if (d.event == l.event) best = std::max(best, iou({l.start, l.end}, {d.start, d.end}));
    std::string actors;
    for (uint64_t a : d.actors) actors += (actors.empty() ? " track " : ",") + std::to_string(a);
    char conf[32];
    std::snprintf(conf, sizeof conf, " P %.2f", d.confidence);
    rows.push_back({d.start, d.end, best, "found #" + std::to_string(d.id) + " " + d.event + actors + conf});
  }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.start < b.start; });
  std::printf("events of %s:\n", name.c_str());
  for (const Row& r : rows) std::printf("  %8.2f %8.2f  IoU %.2f  %s\n", r.start, r.end, r.best, r.what.c_str());
}

int scoreRecorded(const std::vector<std::string>& files, const std::vector<std::string>& events, bool replay,
                  const std::string& model_path, bool subevents, bool list) {
  if (files.empty() || files.size() % 2) {
    usage();
    return 2;
  }
  std::unique_ptr<Model> model;
  if (replay) model = std::make_unique<Model>(Model::load(model_path));
  std::vector<Detection> found;
  std::vector<LabelledInterval> labels;
  RejectionTally tally;
  try {
    for (std::size_t i = 0; i < files.size(); i += 2) {
      std::vector<LabelledInterval> l = readGroundTruthEvents(files[i]);
      std::vector<Detection> d;
      if (replay) {
        const std::vector<FrameObs> frames = readTrajectories(files[i + 1]);
        std::vector<Rejection> rejected;
        d = recogniseAll(*model, frames, nullptr, &rejected);
        tally.add(rejected, l);
        if (list)
          for (const Rejection& r : rejected) {
            std::string actors;
            for (uint64_t a : r.actors) actors += (actors.empty() ? " track " : ",") + std::to_string(a);
            std::printf("  %8.2f %8.2f  not reported: %s%s P %.2f (%s)\n", r.start, r.end, r.event.c_str(),
                        actors.c_str(), r.confidence, definitionFailureName(r.why));
          }
        if (subevents) printSubEvents(*model, frames, files[i + 1]);
      } else d = readRecordedEvents(files[i + 1]);
      if (list) printList(files[i + 1], l, d);
      // Drives follow one another on one time line, 1e6 s apart.
      const double offset = 1e6 * double(i / 2);
      for (LabelledInterval& x : l) {
        x.start += offset;
        x.end += offset;
        labels.push_back(x);
      }
      for (Detection& x : d) {
        x.start += offset;
        x.end += offset;
        found.push_back(std::move(x));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-events: %s\n", e.what());
    return 1;
  }
  std::printf("ppd-eval-events: %zu drives, events %s\n", files.size() / 2,
              replay ? ("recognised again with " + model_path).c_str() : "as recorded");
  printScores(events, found, labels);
  if (replay && g_checks) tally.print("Checks at report time:");
  return 0;
}

struct Result {
  Counts prob[2], det[2];  // [IoU, coverage]
};

void plot(const std::string& path, const std::map<std::string, std::vector<std::pair<double, double>>>& curves) {
  const int W = 900, H = 700, L = 80, B = 70, R = 260, T = 40;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double recall, double precision) {
    return cv::Point(L + int(recall * (W - L - R)), H - B - int(precision * (H - B - T)));
  };
  for (int i = 0; i <= 10; i++) {
    const double v = i / 10.0;
    cv::line(img, px(v, 0), px(v, 1), cv::Scalar(225, 225, 225), 1);
    cv::line(img, px(0, v), px(1, v), cv::Scalar(225, 225, 225), 1);
    char s[8];
    std::snprintf(s, sizeof s, "%.1f", v);
    cv::putText(img, s, px(v, 0) + cv::Point(-12, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, s, px(0, v) + cv::Point(-40, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  cv::rectangle(img, px(0, 1), px(1, 0), cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "recall", cv::Point(L + (W - L - R) / 2 - 25, H - 20), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "precision", cv::Point(5, T - 12), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1);
  const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                                {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23},
                                {0, 0, 0}};
  int k = 0;
  for (const auto& [name, pts] : curves) {
    const cv::Scalar c = name == "total" ? cv::Scalar(0, 0, 0) : colours[k % 10];
    for (std::size_t i = 1; i < pts.size(); i++)
      cv::line(img, px(pts[i - 1].second, pts[i - 1].first), px(pts[i].second, pts[i].first), c,
               name == "total" ? 3 : 2, cv::LINE_AA);
    const cv::Point at(W - R + 20, T + 20 + 24 * k);
    cv::line(img, at + cv::Point(0, -5), at + cv::Point(30, -5), c, 3);
    cv::putText(img, name, at + cv::Point(38, 0), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
    k++;
  }
  cv::imwrite(path, img);
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = PPD_SCENARIO_SOURCE_DIR, csv, png, explain, model_path;
  double drive_s = 0;
  uint64_t drive_seed = 1000;
  int occurrences = 10, train = 5, rounds = 50, sub_clips = 10;
  double fps = 10;
  uint64_t seed = 1;
  bool incremental = false, score = false, replay = false, subevents = false, list = false;
  std::vector<std::string> score_files;
  NoiseModel noise;
  std::vector<std::string> events = kPaperEvents;
  events.insert(events.end(), kExtraEvents.begin(), kExtraEvents.end());
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenarios") dir = value();
    else if (a == "--occurrences") occurrences = std::atoi(value().c_str());
    else if (a == "--train") train = std::atoi(value().c_str());
    else if (a == "--rounds") rounds = std::atoi(value().c_str());
    else if (a == "--fps") fps = std::atof(value().c_str());
    else if (a == "--seed") seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--subevent-clips") sub_clips = std::atoi(value().c_str());
    else if (a == "--no-noise") noise.enabled = false;
    else if (a == "--noise-scale") {
      // Every sigma and the miss rate times K: how the recogniser degrades.
      const double k = std::atof(value().c_str());
      for (double* v : {&noise.lateral_sigma, &noise.lateral_per_m, &noise.forward_sigma, &noise.forward_per_m,
                        &noise.range_bias, &noise.velocity_sigma, &noise.velocity_per_m, &noise.speed_scale,
                        &noise.speed_sigma, &noise.speed_per_mps, &noise.accel_sigma, &noise.yaw_rate_sigma})
        *v *= k;
      noise.miss_rate = std::min(0.9, noise.miss_rate * k);
    }
    else if (a == "--incremental") incremental = true;
    else if (a == "--csv") csv = value();
    else if (a == "--plot") png = value();
    else if (a == "--explain") explain = value();
    else if (a == "--model") model_path = value();
    else if (a == "--drive") drive_s = std::atof(value().c_str());
    else if (a == "--drive-seed") drive_seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--score") score = true;
    else if (a == "--replay") replay = true;
    else if (a == "--subevents") subevents = true;
    else if (a == "--list") list = true;
    else if (a == "--no-checks") g_checks = false;
    else if (a == "--events") {
      events.clear();
      std::string s = value();
      for (std::size_t p = 0; p <= s.size();) {
        const std::size_t q = std::min(s.find(',', p), s.size());
        if (q > p) events.push_back(s.substr(p, q - p));
        p = q + 1;
      }
    } else if (score && !a.empty() && a[0] != '-') {
      score_files.push_back(a);
    } else {
      usage();
      return 2;
    }
  }
  if (score) {
    if (model_path.empty()) model_path = std::string(PPD_MODEL_SOURCE_DIR) + "/events-default.json";
    return scoreRecorded(score_files, events, replay, model_path, subevents, list);
  }
  if (occurrences < 2 || train < 1 || train >= occurrences || rounds < 1 || !(fps > 0)) {
    usage();
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> files = sim::libraryScenarios({dir});
  if (files.empty()) {
    std::fprintf(stderr, "ppd-eval-events: no scenarios in %s\n", dir.c_str());
    return 1;
  }
  if (drive_s > 0) {
    // A trained model, online, over one continuous drive of chapters drawn at
    // random from the library (seeds it was not trained on).
    if (model_path.empty()) model_path = std::string(PPD_MODEL_SOURCE_DIR) + "/events-default.json";
    const Model model = Model::load(model_path);
    sim::Drive drive = sim::Drive::random(files, drive_seed, drive_s);
    drive.setFps(fps);
    const ObservedClip clip = observe(drive, noise, drive_seed, "drive");
    double late = 0;
    std::vector<Rejection> rejected;
    const std::vector<Detection> found = recogniseAll(model, clip.frames, &late, &rejected);
    std::printf("ppd-eval-events: %s online over a %.0f s drive (seed %llu, %zu chapters, %.0f fps, noise %s); "
                "latest report %.2f s after an event's end\n",
                model_path.c_str(), drive.duration(), (unsigned long long)drive_seed, drive.chapters().size(), fps,
                noise.enabled ? "on" : "off", late);
    printScores(events, found, clip.labels);
    if (g_checks) {
      RejectionTally tally;
      tally.add(rejected, clip.labels);
      tally.print("Checks at report time:");
    }
    return 0;
  }

  // Sub-event classifiers from seeds the evaluation never uses.
  SubEventModel sub;
  for (const std::string& f : files)
    for (int s = 0; s < sub_clips; s++) learnSubEvents(sub, observeScenario(f, 1001 + uint64_t(s), noise, fps));

  // The scenario set: clips[scenario][occurrence].
  std::vector<std::vector<Clip>> clips(files.size());
  for (std::size_t f = 0; f < files.size(); f++)
    for (int s = 1; s <= occurrences; s++) clips[f].push_back(toClip(sub, observeScenario(files[f], uint64_t(s), noise, fps)));
  std::fprintf(stderr, "ppd-eval-events: %zu scenarios x %d clips ready in %.1f s\n", files.size(), occurrences,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

  const int n_thr = 51;
  std::map<std::string, std::vector<Result>> per_round;  // event -> one per round
  std::map<std::string, std::vector<Counts>> pr;         // event -> counts per threshold (IoU)
  sim::Random rng(seed);
  RejectionTally tally;  // of the probabilistic detections, over all rounds
  for (int r = 0; r < rounds; r++) {
    std::vector<Clip> training;
    std::vector<const Clip*> testing;
    for (auto& sc : clips) {
      std::vector<int> idx(sc.size());
      for (std::size_t i = 0; i < idx.size(); i++) idx[i] = int(i);
      for (std::size_t i = idx.size() - 1; i > 0; i--) std::swap(idx[i], idx[std::size_t(rng.below(int(i + 1)))]);
      for (std::size_t i = 0; i < idx.size(); i++) {
        if (int(i) < train) training.push_back(sc[std::size_t(idx[i])]);
        else testing.push_back(&sc[std::size_t(idx[i])]);
      }
    }
    // Presented one by one in random order, as in the paper.
    for (std::size_t i = training.size() - 1; i > 0; i--) std::swap(training[i], training[std::size_t(rng.below(int(i + 1)))]);
    const Model model = learnModel(sub, training, events, incremental);

    if (r == 0 && !explain.empty()) {
      if (const EventModel* em = model.find(explain)) {
        std::printf("%s: anchor %s, offsets %+.2f %+.2f s, %zu examples\n%s", explain.c_str(),
                    vocabulary()[std::size_t(em->anchor)].name.c_str(), em->start_offset, em->end_offset,
                    em->tree.examples().size(), em->tree.describe().c_str());
        for (const Clip* c : testing) {
          std::string line;
          for (const LabelledInterval& l : c->labels)
            if (l.event == explain) line += " label[" + std::to_string(l.start) + "," + std::to_string(l.end) + "]";
          for (const Detection& d : candidates(model, c->intervals, nullptr))
            if (d.event == explain) {
              char b[160];
              std::snprintf(b, sizeof b, " cand[%.1f,%.1f p=%.2f d=%d]", d.start, d.end, d.confidence, int(d.deterministic));
              line += b;
            }
          if (!line.empty()) std::printf("  %s:%s\n", c->id.c_str(), line.c_str());
        }
      }
    }
    std::map<std::string, Result> res;
    std::map<std::string, std::vector<Counts>> thr_counts;
    for (const std::string& e : events) thr_counts[e].assign(n_thr, Counts());
    for (const Clip* c : testing) {
      const std::vector<Detection> cand = candidates(model, c->intervals, nullptr);
      const WorldHistory* world = g_checks ? &c->world : nullptr;
      for (const std::string& e : events) {
        const EventModel* em = model.find(e);
        std::vector<LabelledInterval> labels;
        for (const LabelledInterval& l : c->labels)
          if (l.event == e) labels.push_back(l);
        std::vector<Detection> prob, det;
        for (const Detection& d : cand) {
          if (d.event != e) continue;
          if (d.confidence >= (em ? em->threshold : 0.5)) prob.push_back(d);
          if (d.deterministic) det.push_back(d);
        }
        std::vector<Rejection> rejected;
        prob = suppress(prob, model.context.join, world, DefinitionSettings(), &rejected);
        tally.add(rejected, labels);
        det = suppress(det, model.context.join, world);
        Result& x = res[e];
        for (int o = 0; o < 2; o++) {
          const Overlap ov = o ? Overlap::Coverage : Overlap::IoU;
          x.prob[o] += match(prob, labels, ov);
          x.det[o] += match(det, labels, ov);
        }
        for (int k = 0; k < n_thr; k++) {
          std::vector<Detection> at;
          for (const Detection& d : cand)
            if (d.event == e && d.confidence >= double(k) / (n_thr - 1)) at.push_back(d);
          thr_counts[e][std::size_t(k)] += match(suppress(at, model.context.join, world), labels, Overlap::IoU);
        }
      }
    }
    for (const std::string& e : events) {
      per_round[e].push_back(res[e]);
      auto& acc = pr[e];
      if (acc.empty()) acc.assign(n_thr, Counts());
      for (int k = 0; k < n_thr; k++) acc[std::size_t(k)] += thr_counts[e][std::size_t(k)];
    }
    if ((r + 1) % 10 == 0) std::fprintf(stderr, "  round %d/%d\n", r + 1, rounds);
  }

  // Per round F1, averaged over rounds (the totals micro-average the events of a round).
  auto report = [&](const std::vector<std::string>& set, const char* title) {
    std::printf("\n%s\n%-24s %8s %8s %8s %8s | %8s %8s %8s %8s\n", title, "event", "P prob", "R prob", "F1 prob",
                "F1 det", "P cov", "R cov", "F1 prob", "F1 det");
    std::vector<double> tot(6, 0.0);
    for (int r = 0; r < rounds; r++) {
      Counts a[4];
      for (const std::string& e : set) {
        const Result& x = per_round[e][std::size_t(r)];
        a[0] += x.prob[0];
        a[1] += x.det[0];
        a[2] += x.prob[1];
        a[3] += x.det[1];
      }
      tot[0] += a[0].precision();
      tot[1] += a[0].recall();
      tot[2] += a[0].f1();
      tot[3] += a[1].f1();
      tot[4] += a[2].f1();
      tot[5] += a[3].f1();
    }
    for (const std::string& e : set) {
      double v[8] = {};
      for (const Result& x : per_round[e]) {
        v[0] += x.prob[0].precision();
        v[1] += x.prob[0].recall();
        v[2] += x.prob[0].f1();
        v[3] += x.det[0].f1();
        v[4] += x.prob[1].precision();
        v[5] += x.prob[1].recall();
        v[6] += x.prob[1].f1();
        v[7] += x.det[1].f1();
      }
      std::printf("%-24s", e.c_str());
      for (int k = 0; k < 8; k++) std::printf(" %8.3f%s", v[k] / rounds, k == 3 ? " |" : "");
      std::printf("\n");
    }
    std::printf("%-24s %8.3f %8.3f %8.3f %8.3f | %8s %8s %8.3f %8.3f\n", "total", tot[0] / rounds, tot[1] / rounds,
                tot[2] / rounds, tot[3] / rounds, "", "", tot[4] / rounds, tot[5] / rounds);
  };
  std::printf("ppd-eval-events: %zu scenarios, %d clips each, %d for training, %d rounds, %.0f fps, noise %s\n",
              files.size(), occurrences, train, rounds, fps, noise.enabled ? "on" : "off");
  std::vector<std::string> paper, extra;
  for (const std::string& e : events)
    (std::find(kPaperEvents.begin(), kPaperEvents.end(), e) != kPaperEvents.end() ? paper : extra).push_back(e);
  if (!paper.empty()) report(paper, "The paper's six events (IoU >= 0.5 | coverage > 0.5)");
  if (!extra.empty()) report(events, "All events (IoU >= 0.5 | coverage > 0.5)");
  if (g_checks) tally.print("Checks at report time (probabilistic detections, all rounds):");

  std::map<std::string, std::vector<std::pair<double, double>>> curves;
  std::vector<Counts> total(n_thr);
  for (const std::string& e : events)
    for (int k = 0; k < n_thr; k++) {
      const Counts& c = pr[e][std::size_t(k)];
      curves[e].emplace_back(c.precision(), c.recall());
      total[std::size_t(k)] += c;
    }
  for (int k = 0; k < n_thr; k++) curves["total"].emplace_back(total[std::size_t(k)].precision(), total[std::size_t(k)].recall());
  if (!csv.empty()) {
    FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "ppd-eval-events: cannot write %s\n", csv.c_str());
      return 1;
    }
    std::fprintf(f, "event,threshold,precision,recall\n");
    for (const auto& [e, pts] : curves)
      for (int k = 0; k < n_thr; k++)
        std::fprintf(f, "%s,%.2f,%.4f,%.4f\n", e.c_str(), double(k) / (n_thr - 1), pts[std::size_t(k)].first,
                     pts[std::size_t(k)].second);
    std::fclose(f);
  }
  if (!png.empty()) plot(png, curves);
  std::fprintf(stderr, "ppd-eval-events: %.1f s\n",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}
