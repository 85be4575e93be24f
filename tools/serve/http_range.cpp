#include "http_range.hpp"

#include <cctype>
#include <optional>
#include <string>

namespace ppd::serve {

namespace {

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Decimal digits only; a value past 2^64 - 1 saturates (a first byte that
// large is past any file's end, a last byte that large means "to the end").
std::optional<std::uint64_t> digits(std::string_view s) {
  if (s.empty()) return std::nullopt;
  std::uint64_t v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t d = std::uint64_t(c - '0');
    v = v > (UINT64_MAX - d) / 10 ? UINT64_MAX : v * 10 + d;
  }
  return v;
}

}  // namespace

RangeAnswer answerRange(const char* header, std::uint64_t size) {
  RangeAnswer whole;
  if (!header) return whole;
  std::string_view spec = trimmed(header);
  constexpr std::string_view kUnit = "bytes=";
  if (spec.size() < kUnit.size()) return whole;
  for (std::size_t i = 0; i < kUnit.size(); i++)
    if (std::tolower(static_cast<unsigned char>(spec[i])) != kUnit[i]) return whole;
  spec.remove_prefix(kUnit.size());

  RangeAnswer refused;
  refused.kind = RangeAnswer::Kind::Unsatisfiable;
  // One range: a list (even "0-,0-") is refused before any part of it is
  // looked at, so its length costs nothing.
  if (spec.find(',') != std::string_view::npos) return refused;
  spec = trimmed(spec);
  const std::size_t dash = spec.find('-');
  if (dash == std::string_view::npos) return whole;
  const std::optional<std::uint64_t> first = digits(trimmed(spec.substr(0, dash)));
  const std::optional<std::uint64_t> last = digits(trimmed(spec.substr(dash + 1)));
  if (!first && !last) return whole;
  if (!first && trimmed(spec.substr(0, dash)).size() > 0) return whole;  // "x-5"
  if (!last && trimmed(spec.substr(dash + 1)).size() > 0) return whole;  // "5-x"

  RangeAnswer out;
  out.kind = RangeAnswer::Kind::Partial;
  if (!first) {  // "-n": the last n bytes
    if (*last == 0 || size == 0) return refused;
    out.first = *last >= size ? 0 : size - *last;
    out.last = size - 1;
    return out;
  }
  if (last && *last < *first) return whole;  // not a valid range: ignored
  if (*first >= size) return refused;
  out.first = *first;
  out.last = !last || *last >= size ? size - 1 : *last;
  return out;
}

}  // namespace ppd::serve
