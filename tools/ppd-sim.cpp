// ppd-sim: writes a simulated drive to a video file (VP8/WebM or H.264/MP4)
// with its ground truth, through ppdsimsrc.
//
//   ppd-sim --scenario overtake --seed 3 --output overtake.webm
//   ppd-sim --scenario drive --duration 600 --output drive.mp4
#include <gst/gst.h>

#include <cstdio>
#include <string>

namespace {

std::string quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  gchar* scenario = g_strdup("drive");
  gchar* output = g_strdup("drive.webm");
  gchar* truth = nullptr;
  gchar* textures = nullptr;
  gint64 seed = 1;
  gdouble duration = 120, noise = 1.0;
  gint width = 0, height = 0, fps = 0;
  const GOptionEntry entries[] = {
      {"scenario", 's', 0, G_OPTION_ARG_STRING, &scenario,
       "Scenario file or library name, a comma-separated list, or \"drive\" (default)", "NAME"},
      {"seed", 0, 0, G_OPTION_ARG_INT64, &seed, "Seed for the scenario's ranges (default 1)", "N"},
      {"duration", 'd', 0, G_OPTION_ARG_DOUBLE, &duration, "Length of a random drive, s (default 120)", "S"},
      {"output", 'o', 0, G_OPTION_ARG_FILENAME, &output, "Video file: .webm (VP8) or .mp4 (H.264)", "FILE"},
      {"ground-truth", 'g', 0, G_OPTION_ARG_FILENAME, &truth,
       "Ground-truth JSON (default: the output's name with .json)", "FILE"},
      {"width", 0, 0, G_OPTION_ARG_INT, &width, "Frame width (default: the scenario's camera)", "PX"},
      {"height", 0, 0, G_OPTION_ARG_INT, &height, "Frame height", "PX"},
      {"fps", 0, 0, G_OPTION_ARG_INT, &fps, "Frame rate", "HZ"},
      {"texture-folder", 0, 0, G_OPTION_ARG_FILENAME, &textures, "Images for vehicle rears", "DIR"},
      {"noise", 0, 0, G_OPTION_ARG_DOUBLE, &noise, "Sensor noise, grey levels (default 1)", "SIGMA"},
      {nullptr, 0, 0, G_OPTION_ARG_NONE, nullptr, nullptr, nullptr}};
  GOptionContext* ctx = g_option_context_new("- write a simulated drive and its ground truth");
  g_option_context_add_main_entries(ctx, entries, nullptr);
  g_option_context_add_group(ctx, gst_init_get_option_group());
  GError* err = nullptr;
  if (!g_option_context_parse(ctx, &argc, &argv, &err)) {
    std::fprintf(stderr, "ppd-sim: %s\n", err->message);
    return 2;
  }
  g_option_context_free(ctx);

  const std::string out = output;
  std::string gt = truth ? truth : out.substr(0, out.rfind('.')) + ".json";
  if (gt == out) gt += ".json";
  std::string encode;
  if (endsWith(out, ".mp4")) {
    encode = "openh264enc complexity=low ! h264parse ! mp4mux";
  } else if (endsWith(out, ".webm")) {
    // libvpx's good-quality mode: the same drive gives the same file on any
    // machine (realtime mode adapts to the CPU left), and as fast here.
    encode = "vp8enc cpu-used=8 threads=2 target-bitrate=4000000 keyframe-max-dist=30 ! webmmux";
  } else {
    std::fprintf(stderr, "ppd-sim: the output must end in .webm or .mp4\n");
    return 2;
  }
  std::string caps = "video/x-raw";
  if (width > 0) caps += ",width=" + std::to_string(width);
  if (height > 0) caps += ",height=" + std::to_string(height);
  if (fps > 0) caps += ",framerate=" + std::to_string(fps) + "/1";
  std::string desc = "ppdsimsrc name=src scenario=" + quote(scenario) + " seed=" + std::to_string(seed) +
                     " drive-duration=" + std::to_string(duration) + " noise=" + std::to_string(noise) +
                     " ground-truth=" + quote(gt);
  if (textures) desc += std::string(" texture-folder=") + quote(textures);
  desc += " ! " + caps + " ! videoconvert ! video/x-raw,format=I420 ! " + encode + " ! filesink location=" + quote(out);

  GstElement* pipeline = gst_parse_launch(desc.c_str(), &err);
  if (!pipeline) {
    std::fprintf(stderr, "ppd-sim: %s\n(is the ppd plugin on GST_PLUGIN_PATH?)\n", err->message);
    return 1;
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  int rc = 0;
  for (bool done = false; !done;) {
    GstMessage* msg = gst_bus_timed_pop_filtered(bus, GST_SECOND,
                                                 GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
    gint64 pos = 0;
    if (gst_element_query_position(pipeline, GST_FORMAT_TIME, &pos))
      std::fprintf(stderr, "\r%s: %.1f s rendered", out.c_str(), double(pos) / GST_SECOND);
    if (!msg) continue;
    if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
      GError* e = nullptr;
      gchar* dbg = nullptr;
      gst_message_parse_error(msg, &e, &dbg);
      std::fprintf(stderr, "\nppd-sim: %s\n%s\n", e->message, dbg ? dbg : "");
      g_error_free(e);
      g_free(dbg);
      rc = 1;
    }
    done = true;
    gst_message_unref(msg);
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(bus);
  gst_object_unref(pipeline);
  if (rc == 0) std::fprintf(stderr, "\nwrote %s and %s\n", out.c_str(), gt.c_str());
  g_free(scenario);
  g_free(output);
  g_free(truth);
  g_free(textures);
  return rc;
}
