// ppd-bench-pipeline: the end-to-end benchmark (issue 10). For each video,
// frames per second of decoding alone, then of each element added in turn,
// up to the whole default pipeline (ppd-record's for a file: the same queues,
// the diary with its clips), all measured in one run; then the CPU time of
// each element, from a run with a queue before every element (each element
// in a thread of its own, named after that queue); and the peak memory of
// each stage.
//
//   ppd-bench-pipeline [--detector hog|dnn] [--model PATH] [--fx PX] [--camera-height M]
//                      [--interval N|auto] [--max-interval N] [--threads N] [--detect-props "P=V ..."] [--no-clips] VIDEO...
//
// Each stage runs in a child process of its own (a fresh GStreamer, its own
// peak RSS), one after the other, decoding as fast as it can (no clock).
// Wall time is the figure that matters for keeping up with a camera; the
// machine's other load shows in it, so compare stages of the same run.
// Finds the plugin through GST_PLUGIN_PATH, else in the build folder it was
// built in.
#include <gst/gst.h>

#include <dirent.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Options {
  std::string detector = "hog-dalal-triggs";
  std::string model;
  double fx = 0, camera_height = 0;
  int interval = -1;     // -1: the element's default; 0: auto (ppddetect interval=0)
  int max_interval = 0;  // 0: the element's default
  int threads = -2;      // ppddetect threads=; -2: the element's default
  std::string detect_props;  // more ppddetect properties, as gst-launch writes them
  bool clips = true;
  std::vector<std::string> videos;
};

struct StageResult {
  bool ok = false;
  std::string error;
  long frames = 0;
  double wall_s = 0, cpu_s = 0, peak_mb = 0;
  std::map<std::string, double> thread_cpu_s;  // by thread name
};

// The chain's elements with the options' properties, in pipeline order.
struct Element {
  const char* label;
  std::string desc;
};

std::vector<Element> chain(const Options& o, const std::string& dir) {
  std::string odometry = "ppdodometry";
  if (o.fx > 0) odometry += " fx=" + std::to_string(o.fx) + " fy=" + std::to_string(o.fx);
  if (o.camera_height > 0) odometry += " camera-height=" + std::to_string(o.camera_height);
  std::string detect = "ppddetect detector=" + o.detector;
  if (!o.model.empty()) detect += " model=\"" + o.model + "\"";
  if (o.interval >= 0) detect += " interval=" + std::to_string(o.interval);
  if (o.max_interval > 0) detect += " max-interval=" + std::to_string(o.max_interval);
  if (o.threads >= -1) detect += " threads=" + std::to_string(o.threads);
  if (!o.detect_props.empty()) detect += " " + o.detect_props;
  std::string track = "ppdtrack";
  if (o.detector == "dnn") track += " birth-score=0.3";  // as ppd-record
  std::string sink = "ppddiarysink location=\"" + dir + "/diary.db\"";
  if (o.clips) sink += " clip-folder=\"" + dir + "/clips\"";
  return {{"videoconvert", "videoconvert ! video/x-raw,format=I420"},
          {"ppdodometry", odometry},
          {"ppddetect", detect},
          {"ppdtrack", track},
          {"ppdevents", "ppdevents"},
          {"ppddiarysink", sink}};
}

// Stage k: decoding and the first k elements, with ppd-record's queues (a
// thread for the decoder, one for the odometry, one for the detector, one
// for the rest); k = 0:
// decoding alone. `per_element`: a queue before every element instead.
std::string stageLine(const std::string& video, const std::vector<Element>& elements, std::size_t k,
                      bool per_element) {
  std::string line = "filesrc location=\"" + video + "\" ! decodebin";
  for (std::size_t i = 0; i < k; i++) {
    const Element& e = elements[i];
    if (per_element)
      line += std::string(" ! queue name=t-") + (e.label + (e.label[0] == 'p' ? 3 : 0));
    else if (i == 0)
      line += " ! queue";
    else if (i == 2 || i == 3)
      line += " ! queue max-size-buffers=1 max-size-bytes=0 max-size-time=0";
    line += " ! " + e.desc;
  }
  if (k < elements.size()) line += " ! fakesink name=sink sync=false";
  return line;
}

GstPadProbeReturn countFrame(GstPad*, GstPadProbeInfo*, gpointer data) {
  (*static_cast<long*>(data))++;
  return GST_PAD_PROBE_OK;
}

double processCpuS() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// CPU seconds of each live thread of this process, by name (threads of the
// same name summed); from schedstat, in nanoseconds (stat counts 10 ms ticks).
std::map<std::string, double> threadCpu() {
  std::map<std::string, double> out;
  DIR* d = opendir("/proc/self/task");
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    const std::string base = std::string("/proc/self/task/") + e->d_name;
    std::ifstream comm(base + "/comm"), sched(base + "/schedstat");
    std::string name;
    double on_cpu_ns = 0;
    if (std::getline(comm, name) && sched >> on_cpu_ns) out[name] += on_cpu_ns * 1e-9;
  }
  closedir(d);
  return out;
}

// In the child: runs `line` to EOS and fills `r`.
void runStage(const std::string& line, StageResult& r) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(line.c_str(), &err);
  if (!p || err) {
    r.error = err ? err->message : "cannot parse";
    g_clear_error(&err);
    if (p) gst_object_unref(p);
    return;
  }
  // The frames that reach the end: the fakesink's, or the diary sink's.
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  if (!sink) {
    GstIterator* it = gst_bin_iterate_sinks(GST_BIN(p));
    GValue v = G_VALUE_INIT;
    if (gst_iterator_next(it, &v) == GST_ITERATOR_OK) sink = GST_ELEMENT(g_value_dup_object(&v));
    g_value_unset(&v);
    gst_iterator_free(it);
  }
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, countFrame, &r.frames, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);

  const double cpu0 = processCpuS();
  const gint64 t0 = g_get_monotonic_time();
  gst_element_set_state(p, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(p);
  GstMessage* m = gst_bus_timed_pop_filtered(bus, 3 * 3600 * GST_SECOND,
                                             GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  r.wall_s = double(g_get_monotonic_time() - t0) / G_USEC_PER_SEC;
  // Before the streaming threads end with the pipeline.
  r.thread_cpu_s = threadCpu();
  if (!m) {
    r.error = "no EOS within 3 hours";
  } else if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gst_message_parse_error(m, &e, nullptr);
    r.error = e ? e->message : "error";
    g_clear_error(&e);
  } else {
    r.ok = true;
  }
  if (m) gst_message_unref(m);
  gst_object_unref(bus);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  r.cpu_s = processCpuS() - cpu0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  r.peak_mb = double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

// Runs the stage in a child process; its result comes back over a pipe as
// "key value" lines.
StageResult runInChild(const std::string& line) {
  StageResult r;
  int fds[2];
  if (pipe(fds) != 0) {
    r.error = "pipe failed";
    return r;
  }
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    gst_init(nullptr, nullptr);
    StageResult c;
    runStage(line, c);
    std::ostringstream out;
    out << "ok " << (c.ok ? 1 : 0) << "\nframes " << c.frames << "\nwall " << c.wall_s << "\ncpu " << c.cpu_s
        << "\npeak " << c.peak_mb << "\n";
    for (const auto& [name, s] : c.thread_cpu_s) out << "thread " << s << " " << name << "\n";
    if (!c.error.empty()) out << "error " << c.error << "\n";
    const std::string text = out.str();
    if (write(fds[1], text.data(), text.size()) < 0) _exit(2);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, std::size_t(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  std::istringstream in(text);
  for (std::string key; in >> key;) {
    if (key == "ok") { int v = 0; in >> v; r.ok = v != 0; }
    else if (key == "frames") in >> r.frames;
    else if (key == "wall") in >> r.wall_s;
    else if (key == "cpu") in >> r.cpu_s;
    else if (key == "peak") in >> r.peak_mb;
    else if (key == "thread") {
      double s = 0;
      std::string name;
      in >> s;
      std::getline(in >> std::ws, name);
      r.thread_cpu_s[name] += s;
    } else if (key == "error") std::getline(in >> std::ws, r.error);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    r.error = "the stage's process " + std::string(WIFSIGNALED(status) ? "was killed by a signal" : "failed");
  return r;
}

// A whole number in [lo, hi], or a message and false.
bool integerArg(const char* name, const char* v, int lo, int hi, int& out) {
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (end == v || *end || n < lo || n > hi) {
    std::fprintf(stderr, "ppd-bench-pipeline: %s wants %d..%d, not \"%s\"\n", name, lo, hi, v);
    return false;
  }
  out = int(n);
  return true;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto value = [&](void) -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--detector" && (v = value())) o.detector = std::strcmp(v, "hog") == 0 ? "hog-dalal-triggs" : v;
    else if (a == "--model" && (v = value())) o.model = v;
    else if (a == "--fx" && (v = value())) o.fx = std::atof(v);
    else if (a == "--camera-height" && (v = value())) o.camera_height = std::atof(v);
    else if (a == "--interval" && (v = value())) {
      if (!std::strcmp(v, "auto")) o.interval = 0;
      else if (!integerArg("--interval", v, 1, 1000, o.interval)) return false;
    } else if (a == "--max-interval" && (v = value())) {
      if (!integerArg("--max-interval", v, 1, 1000, o.max_interval)) return false;
    } else if (a == "--threads" && (v = value())) {
      if (!integerArg("--threads", v, -1, 256, o.threads)) return false;
    } else if (a == "--detect-props" && (v = value()))  // repeated: all of them, in order
      o.detect_props += (o.detect_props.empty() ? "" : " ") + std::string(v);
    else if (a == "--no-clips") o.clips = false;
    else if (!a.empty() && a[0] != '-') o.videos.push_back(a);
    else return false;
  }
  return !o.videos.empty();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: ppd-bench-pipeline [--detector hog|dnn] [--model PATH] [--fx PX] [--camera-height M]\n"
                 "                          [--interval N|auto] [--max-interval N] [--threads N] [--detect-props 'P=V ...'] [--no-clips] VIDEO...\n");
    return 2;
  }
#ifdef PPD_PLUGIN_BUILD_DIR
  if (!g_getenv("GST_PLUGIN_PATH")) g_setenv("GST_PLUGIN_PATH", PPD_PLUGIN_BUILD_DIR, TRUE);
#endif
  int status = 0;
  for (const std::string& video : o.videos) {
    gchar* tmp = g_dir_make_tmp("ppd-bench-pipeline-XXXXXX", nullptr);
    const std::string dir = tmp ? tmp : "/tmp";
    g_free(tmp);
    const std::vector<Element> elements = chain(o, dir);
    std::string every;
    if (o.interval > 0) every = ", every " + std::to_string(o.interval) + " frames";
    if (o.interval == 0)
      every = ", interval auto" + (o.max_interval > 0 ? " (max " + std::to_string(o.max_interval) + ")" : "");
    if (o.threads >= -1) every += ", OpenCV threads " + std::to_string(o.threads);
    if (!o.detect_props.empty()) every += ", " + o.detect_props;
    std::printf("%s  (detector %s%s)\n", video.c_str(), o.detector.c_str(), every.c_str());
    std::printf("  %-34s %8s %9s %14s %9s\n", "stage", "frames", "fps", "CPU ms/frame", "peak MB");
    double decode_fps = 0, whole_fps = 0;
    for (std::size_t k = 0; k <= elements.size(); k++) {
      const StageResult r = runInChild(stageLine(video, elements, k, false));
      const std::string label = k == 0 ? "decode only"
                                : k == elements.size() ? "whole default pipeline (+ diary)"
                                                       : std::string("+ ") + elements[k - 1].label;
      if (!r.ok) {
        std::printf("  %-34s failed: %s\n", label.c_str(), r.error.c_str());
        status = 1;
        break;
      }
      const double fps = r.wall_s > 0 ? double(r.frames) / r.wall_s : 0;
      std::printf("  %-34s %8ld %9.1f %14.2f %9.0f\n", label.c_str(), r.frames, fps,
                  r.frames ? 1e3 * r.cpu_s / double(r.frames) : 0.0, r.peak_mb);
      std::fflush(stdout);
      if (k == 0) decode_fps = fps;
      if (k == elements.size()) whole_fps = fps;
    }
    if (decode_fps > 0 && whole_fps > 0)
      std::printf("  whole pipeline / decode only: %.3f; real time for 30 fps: %.2fx\n", whole_fps / decode_fps,
                  whole_fps / 30.0);

    // CPU per element: a queue before each, so each runs in its own thread.
    const StageResult r = runInChild(stageLine(video, elements, elements.size(), true));
    if (r.ok && r.frames > 0) {
      std::printf("  CPU per element (a queue before each: the thread that runs it), ms per frame:\n");
      double named = 0, total = 0;
      for (const auto& [name, s] : r.thread_cpu_s) total += s;
      for (const Element& e : elements) {
        const std::string thread = std::string("t-") + (e.label + (e.label[0] == 'p' ? 3 : 0)) + ":src";
        const auto it = r.thread_cpu_s.find(thread.substr(0, 15));  // thread names are cut at 15
        const double s = it == r.thread_cpu_s.end() ? 0 : it->second;
        named += s;
        // ppddetect interval=0 detects on a thread of its own (DetectionWorker).
        const auto worker = std::string(e.label) == "ppddetect" ? r.thread_cpu_s.find("ppd-detect")
                                                                 : r.thread_cpu_s.end();
        if (worker != r.thread_cpu_s.end()) {
          named += worker->second;
          std::printf("    %-16s %8.2f  (%.2f in its detection thread)\n", e.label,
                      1e3 * (s + worker->second) / double(r.frames), 1e3 * worker->second / double(r.frames));
        } else {
          std::printf("    %-16s %8.2f\n", e.label, 1e3 * s / double(r.frames));
        }
      }
      std::printf("    %-16s %8.2f  (decoder and its threads, OpenCV's worker threads, the rest)\n", "other",
                  1e3 * (total - named) / double(r.frames));
      std::printf("    %-16s %8.2f  over %ld frames, %.1f fps with those queues\n", "all threads",
                  1e3 * total / double(r.frames), r.frames, double(r.frames) / r.wall_s);
    } else {
      std::printf("  CPU per element: failed: %s\n", r.error.c_str());
      status = 1;
    }
    std::string rm = "rm -rf '" + dir + "'";
    if (std::system(rm.c_str()) != 0) std::fprintf(stderr, "could not remove %s\n", dir.c_str());
  }
  return status;
}
