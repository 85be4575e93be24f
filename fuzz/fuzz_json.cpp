// lib/ppd/json.cpp: ppd::Json::parse on any bytes. A text it accepts must write
// out (dump) to a text that parses to the same value and writes out the same
// again; a text it refuses must be refused with JsonError and nothing else.
#include "fuzz_common.hpp"

#include "ppd/json.hpp"

#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ppd::Json value;
  try {
    value = ppd::Json::parse(text);
  } catch (const ppd::JsonError& e) {
    FUZZ_CHECK(e.line() >= 1 && e.column() >= 1, "error at line %d column %d", e.line(), e.column());
    return 0;
  }
  const std::string once = value.dump();
  ppd::Json again;
  try {
    again = ppd::Json::parse(once);
  } catch (const ppd::JsonError& e) {
    FUZZ_CHECK(false, "the written text does not parse: %s\n%s", e.what(), once.c_str());
  }
  FUZZ_CHECK(again == value, "parse(dump(v)) != v for\n%s", once.c_str());
  const std::string twice = again.dump();
  FUZZ_CHECK(twice == once, "dump is not stable:\n%s\n%s", once.c_str(), twice.c_str());
  return 0;
}
