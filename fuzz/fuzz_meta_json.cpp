// metadata/ppdmetajson.c: ppd_buffer_add_metas_from_json, the reader of the
// JSON records ppdmetadump writes and ppdsimsrc/ppdevents replay. A record
// it refuses must come with a PPD_META_ERROR; one it accepts must write out
// (ppd_buffer_metas_to_json) to a record that reads back to metas that
// write the same text again.
#include "fuzz_common.hpp"

#include <gst/gst.h>
#include <ppd/ppdmeta.h>

#include <string>

namespace {

const char* const kEveryMeta =
    "{\"version\":1,\"pts\":0,\"ego_motion\":{\"valid\":true},\"objects\":[{\"id\":0}],"
    "\"tracks\":[{\"id\":1}],\"events\":[{\"id\":2,\"type\":\"overtake\"}]}";

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gst_init(nullptr, nullptr);
  // Registers the meta types now: their process-lifetime set-up would
  // otherwise show as a leak of the first input that uses them.
  GstBuffer* warm = gst_buffer_new();
  ppd_buffer_add_metas_from_json(warm, kEveryMeta, nullptr);
  g_free(ppd_buffer_metas_to_json(warm));
  gst_buffer_unref(warm);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  // The API takes a C string: the input up to its first NUL.
  const std::string text(reinterpret_cast<const char*>(data), size);
  GstBuffer* buf = gst_buffer_new();
  GError* err = nullptr;
  const gboolean ok = ppd_buffer_add_metas_from_json(buf, text.c_str(), &err);
  if (!ok) {
    FUZZ_CHECK(err != nullptr, "refused without an error");
    FUZZ_CHECK(err->domain == PPD_META_ERROR, "refused with an error of domain %s: %s",
               g_quark_to_string(err->domain), err->message);
    g_error_free(err);
    gst_buffer_unref(buf);
    return 0;
  }
  FUZZ_CHECK(err == nullptr, "accepted with an error: %s", err->message);
  gchar* once = ppd_buffer_metas_to_json(buf);
  FUZZ_CHECK(once != nullptr, "the accepted metas do not write out");
  GstBuffer* again = gst_buffer_new();
  const gboolean reread = ppd_buffer_add_metas_from_json(again, once, &err);
  FUZZ_CHECK(reread, "the written record does not read back: %s\n%s", err ? err->message : "", once);
  gchar* twice = ppd_buffer_metas_to_json(again);
  FUZZ_CHECK(std::string(once) == twice, "the metas changed through write and read:\n%s\n%s", once, twice);
  g_free(once);
  g_free(twice);
  gst_buffer_unref(again);
  gst_buffer_unref(buf);
  return 0;
}
