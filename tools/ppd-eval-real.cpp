// ppd-eval-real: scores ppd-record runs on real clips against their hand
// labels (tests/data/real-footage.json); tools/eval-real.sh runs it. See
// docs/real-footage.md for what each column means and how the labels were
// made.
//
//   ppd-eval-real --labels FILE --data DIR [--run CLIP MODE METAS DIARY]...
//
// CLIP is a clip name of the labels, MODE a word for the table ("uncal",
// "calib"), METAS the run's ppdmetadump JSON lines (ppd-record --metas),
// DIARY the diary it recorded into (its last drive is the run). Prints one
// table per mode: a row per clip, then totals over all clips, the
// development set and the untouched set; then what each event matched.
#include "eval_real.hpp"
#include "tool_text.hpp"

#include "ppd/diary/diary.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace ppd::evalreal;

namespace {

using ppd::tools::readWholeFile;

struct Run {
  std::string clip, mode, metas, diary;
};

RunInput load(const ClipLabel& L, const Run& r, const std::string& data) {
  RunInput in;
  in.label = L;
  std::istringstream metas(readWholeFile(r.metas));
  std::string line;
  while (std::getline(metas, line))
    if (!line.empty()) in.frames.push_back(parseMetaLine(ppd::Json::parse(line), L.fps));
  const int n = int(in.frames.size());
  if (L.kind == "kitti") {
    double dist = 0;
    in.label_speed = posesSpeeds(readWholeFile(data + "/" + L.poses), L.fps, std::max(n, 1), dist);
    in.label_distance = dist;
  } else {
    in.label_speed.assign(std::size_t(std::max(n, 1)), L.speed_kmh / 3.6);
    in.label_distance = L.speed_kmh / 3.6 * (n - 1) / L.fps;
  }
  ppd::diary::Diary diary(r.diary, ppd::diary::Diary::Mode::ReadOnly);
  const auto drives = diary.drives();
  if (drives.empty()) throw std::runtime_error(r.diary + ": no drive");
  const auto& drive = drives.back();
  in.diary_distance = drive.totals.distance;
  in.diary_stopped = drive.totals.stopped;
  ppd::diary::EventFilter f;
  f.drive_id = drive.id;
  for (const auto& e : diary.events(f)) {
    DetEvent d;
    d.type = e.type;
    d.start = e.start_stream_ns == ppd::diary::kNoTime ? 0 : e.start_stream_ns / 1e9;
    d.end = e.end_stream_ns == ppd::diary::kNoTime ? d.start : e.end_stream_ns / 1e9;
    in.events.push_back(d);
  }
  return in;
}

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

struct Totals {
  int clips = 0, frames = 0, found = 0, missed = 0, false_events = 0, optional_matched = 0;
  int band = 0, seconds = 0, ids_sized = 0, vehicles = 0, dup = 0, jumps = 0;
  double minutes = 0, stopped = 0, sum_abs_dist = 0;
  int n_dist = 0;
  double sum_e2 = 0;  // frame-weighted speed RMS
  int n_speed = 0;
  void add(const ClipScore& s) {
    clips++;
    frames += s.frames;
    found += s.found;
    missed += s.missed;
    false_events += s.false_events;
    optional_matched += s.optional_matched;
    band += s.band_seconds;
    seconds += s.seconds;
    if (s.vehicles > 0) {
      ids_sized += s.track_ids_sized;
      vehicles += s.vehicles;
    }
    dup = std::max(dup, s.duplicate_frames);
    jumps += s.jumps;
    minutes += s.duration / 60;
    if (std::isfinite(s.stopped)) stopped += s.stopped;
    if (std::isfinite(s.distance_pct)) {
      sum_abs_dist += std::fabs(s.distance_pct);
      n_dist++;
    }
    if (std::isfinite(s.speed_rms_pct)) {
      sum_e2 += s.speed_rms_pct * s.speed_rms_pct * s.frames;
      n_speed += s.frames;
    }
  }
};

void printHeader() {
  std::printf("%-24s %-4s %6s %7s %7s %8s %7s %8s %12s %7s %9s %5s %5s\n", "clip", "set", "frames", "speed%", "rms%",
              "80-125", "dist%", "stopped", "found/miss/F", "F/min", "ids/car", "dup", "jumps");
}

void printRow(const ClipScore& s) {
  std::string band = s.kind == "dashcam" ? std::to_string(s.band_seconds) + "/" + std::to_string(s.seconds) : "-";
  std::string ids = s.vehicles > 0 ? fmt("%.2f", double(s.track_ids_sized) / s.vehicles) + " " +
                                         std::to_string(s.track_ids_sized) + "/" + std::to_string(s.vehicles)
                                   : "- (" + std::to_string(s.track_ids_sized) + ")";
  std::string ev = std::to_string(s.found) + "/" + std::to_string(s.missed) + "/" + std::to_string(s.false_events);
  std::printf("%-24s %-4s %6d %7s %7s %8s %7s %7ss %12s %7s %9s %5d %5d\n", s.name.c_str(),
              s.set == "untouched" ? "U" : "D", s.frames, fmt("%+.1f", s.speed_mean_pct).c_str(),
              fmt("%.1f", s.speed_rms_pct).c_str(), band.c_str(), fmt("%+.1f", s.distance_pct).c_str(),
              fmt("%.1f", s.stopped).c_str(), ev.c_str(), fmt("%.2f", s.false_events / (s.duration / 60)).c_str(),
              ids.c_str(), s.duplicate_frames, s.jumps);
}

void printTotals(const char* what, const Totals& t) {
  if (t.clips == 0) return;
  std::string band = t.seconds ? std::to_string(t.band) + "/" + std::to_string(t.seconds) : "-";
  std::string ids = t.vehicles ? fmt("%.2f", double(t.ids_sized) / t.vehicles) + " " + std::to_string(t.ids_sized) +
                                     "/" + std::to_string(t.vehicles)
                               : "-";
  std::string ev = std::to_string(t.found) + "/" + std::to_string(t.missed) + "/" + std::to_string(t.false_events);
  std::printf("%-24s %-4s %6d %7s %7s %8s %7s %7ss %12s %7s %9s %5d %5d\n", what, "", t.frames, "",
              fmt("%.1f", t.n_speed ? std::sqrt(t.sum_e2 / t.n_speed) : NAN).c_str(), band.c_str(),
              fmt("|%.1f|", t.n_dist ? t.sum_abs_dist / t.n_dist : NAN).c_str(), fmt("%.1f", t.stopped).c_str(),
              ev.c_str(), fmt("%.2f", t.false_events / t.minutes).c_str(), ids.c_str(), t.dup, t.jumps);
}

int usage() {
  std::fputs("usage: ppd-eval-real --labels FILE --data DIR [--run CLIP MODE METAS DIARY]...\n", stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string labels_path, data;
  std::vector<Run> runs;
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    if (a == "--labels" && i + 1 < argc) labels_path = argv[++i];
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--run" && i + 4 < argc) {
      runs.push_back({argv[i + 1], argv[i + 2], argv[i + 3], argv[i + 4]});
      i += 4;
    } else return usage();
  }
  if (labels_path.empty()) return usage();
  try {
    const auto labels = parseLabels(ppd::Json::parse(readWholeFile(labels_path)));
    std::vector<std::string> modes;
    std::map<std::string, std::vector<ClipScore>> by_mode;
    for (const Run& r : runs) {
      const ClipLabel* L = nullptr;
      for (const auto& l : labels)
        if (l.name == r.clip) L = &l;
      if (!L) throw std::runtime_error("no labels for clip " + r.clip);
      ClipScore s = scoreClip(load(*L, r, data));
      if (L->frames > 0 && s.frames != L->frames)
        s.notes.push_back("the run has " + std::to_string(s.frames) + " frames, the clip " +
                          std::to_string(L->frames));
      if (!by_mode.count(r.mode)) modes.push_back(r.mode);
      by_mode[r.mode].push_back(s);
    }
    for (const std::string& mode : modes) {
      std::printf("\n== %s ==\n", mode.c_str());
      printHeader();
      Totals all, dev, untouched;
      for (const ClipScore& s : by_mode[mode]) {
        printRow(s);
        all.add(s);
        (s.set == "untouched" ? untouched : dev).add(s);
      }
      printTotals("total: all clips", all);
      printTotals("total: development", dev);
      printTotals("total: untouched", untouched);
      for (const ClipScore& s : by_mode[mode])
        for (const std::string& n : s.notes) std::printf("  %s: %s\n", s.name.c_str(), n.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-real: %s\n", e.what());
    return 1;
  }
  return 0;
}
