// A test suite over one video made once for it, in a folder of its own that
// also takes what the tests write and is removed after the suite.
#pragma once

#include "pipeline.hpp"
#include "temp_dir.hpp"

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

namespace ppd::test {

// Plays `line`, a launch line that ends in a muxer, into `file`; "" or why
// it failed.
inline std::string makeVideo(const std::string& line, const std::filesystem::path& file, double timeout_s) {
  GstElement* p = parseLaunch(line + " ! filesink location=\"" + file.string() + "\"");
  if (!p) return "cannot build: " + line;
  const PipelineResult r = runToEos(p, timeout_s);
  gst_object_unref(p);
  if (r.eos) return "";
  return r.error.empty() ? "no EOS" : r.error;
}

// What a suite's video is.
struct SuiteVideo {
  std::string folder;  // the suite folder's name prefix
  std::string file;    // the video's file name in it
  std::string line;    // the launch line that makes it, up to its muxer
  double timeout_s;    // seconds without progress after which making it failed
};

// The fixture of such a suite; `Suite`, the derived fixture, says what its
// video is with a static SuiteVideo video().
template <typename Suite>
class VideoSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const SuiteVideo v = Suite::video();
    folder_ = std::make_unique<TempDir>(v.folder);
    ASSERT_FALSE(folder_->path().empty()) << "no temporary folder";
    dir_ = folder_->path();
    video_ = dir_ / v.file;
    const std::string err = makeVideo(v.line, video_, v.timeout_s);
    ASSERT_EQ(err, "") << "could not make " << video_;
  }
  static void TearDownTestSuite() { folder_.reset(); }
  void SetUp() override {
    if (video_.empty() || !std::filesystem::exists(video_)) GTEST_FAIL() << "no video " << video_;
  }

  // A new folder `name` in the suite's, for one test's files.
  static std::filesystem::path testFolder(const std::string& name) {
    const std::filesystem::path p = dir_ / name;
    std::filesystem::create_directories(p);
    return p;
  }

  static inline std::unique_ptr<TempDir> folder_;
  static inline std::filesystem::path dir_;
  static inline std::filesystem::path video_;
};

}  // namespace ppd::test
