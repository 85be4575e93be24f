// The one Range request `ppd-diary serve` answers: a single byte range of a
// clip (RFC 9110 section 14), which is all a browser's video element asks
// for when it seeks. Parsed here rather than by libsoup, whose own handling
// turns thousands of ranges into one multipart answer thousands of times the
// file's size, and a first byte past 2^63 into a negative Content-Range.
#pragma once

#include <cstdint>
#include <string_view>

namespace ppd::serve {

struct RangeAnswer {
  enum class Kind {
    Whole,          // no Range, another unit, or not a valid byte range: 200 with the file (RFC 9110 14.2)
    Partial,        // one satisfiable range: 206, bytes first..last
    Unsatisfiable,  // past the end, an empty file, or more than one range: 416, "bytes */size"
  };
  Kind kind = Kind::Whole;
  std::uint64_t first = 0, last = 0;  // inclusive, when Partial
};

// `header` is the Range header's value, or null when the request had none.
RangeAnswer answerRange(const char* header, std::uint64_t size);

}  // namespace ppd::serve
