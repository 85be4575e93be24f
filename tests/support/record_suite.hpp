// The suites that run ppd-record (PPD_RECORD, set by meson) as a child
// over a video made once for them.
#pragma once

#include "child_process.hpp"
#include "video_suite.hpp"

#include <glib.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace ppd::test {

// Starts ppd-record with `args`, output to `log`.
inline Child startRecord(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const char* exe = std::getenv("PPD_RECORD");
  std::vector<std::string> argv = {exe ? exe : "ppd-record"};
  argv.insert(argv.end(), args.begin(), args.end());
  // Under the sanitizers the child gets their runtimes first, as the
  // gst-launch-1.0 of test_diarysink does (ppd-record is instrumented
  // itself, but what it starts need not be). The suite's ASAN_OPTIONS and
  // LSan suppressions stay: a leak in ppd-record fails its exit status.
  gchar** env = g_get_environ();
  if (const char* preload = g_getenv("PPD_SANITIZER_PRELOAD")) env = g_environ_setenv(env, "LD_PRELOAD", preload, TRUE);
  Child c = spawn(argv, env, log);
  g_strfreev(env);
  return c;
}

// A VideoSuite whose tests are skipped outside meson test, where
// PPD_RECORD does not say which ppd-record to run.
template <typename Suite>
class RecordSuite : public VideoSuite<Suite> {
 protected:
  void SetUp() override {
    if (!std::getenv("PPD_RECORD")) GTEST_SKIP() << "PPD_RECORD is not set (run through meson test)";
    VideoSuite<Suite>::SetUp();
  }
};

}  // namespace ppd::test
