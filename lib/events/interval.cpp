#include "ppd/events/interval.hpp"

#include <algorithm>
#include <cmath>

namespace ppd::ev {

double iou(const Interval& a, const Interval& b) {
  const double inter = std::min(a.end, b.end) - std::max(a.start, b.start);
  const double uni = std::max(a.end, b.end) - std::min(a.start, b.start);
  if (inter < 0) return 0.0;
  if (uni <= 0) return 1.0;
  return inter / uni;
}

double coverage(const Interval& detected, const Interval& truth) {
  const double inter = std::min(detected.end, truth.end) - std::max(detected.start, truth.start);
  if (inter < 0) return 0.0;
  const double d = truth.duration();
  return d <= 0 ? 1.0 : inter / d;
}

namespace {

constexpr std::array<const char*, kAllenCount> kNames = {
    "before", "meets", "overlaps", "during", "starts", "finishes", "equals",
    "after", "met-by", "overlapped-by", "contains", "started-by", "finished-by"};

// Violation of "x < y" and of "x = y" under the tolerance.
double lessBy(double x, double y, double tol) { return std::max(0.0, tol - (y - x)); }
double equalBy(double x, double y, double tol) { return std::max(0.0, std::abs(x - y) - tol); }

}  // namespace

const char* allenName(Allen r) { return kNames[std::size_t(r)]; }

std::optional<Allen> allenFromName(const std::string& name) {
  for (int i = 0; i < kAllenCount; i++)
    if (name == kNames[std::size_t(i)]) return Allen(i);
  return std::nullopt;
}

double allenViolation(Allen r, const Interval& a, const Interval& b, double tol) {
  switch (r) {
    case Allen::Before: return lessBy(a.end, b.start, tol);
    case Allen::Meets: return equalBy(a.end, b.start, tol);
    case Allen::Overlaps:
      return lessBy(a.start, b.start, tol) + lessBy(b.start, a.end, tol) + lessBy(a.end, b.end, tol);
    case Allen::During: return lessBy(b.start, a.start, tol) + lessBy(a.end, b.end, tol);
    case Allen::Starts: return equalBy(a.start, b.start, tol) + lessBy(a.end, b.end, tol);
    case Allen::Finishes: return equalBy(a.end, b.end, tol) + lessBy(b.start, a.start, tol);
    case Allen::Equals: return equalBy(a.start, b.start, tol) + equalBy(a.end, b.end, tol);
    case Allen::After: return allenViolation(Allen::Before, b, a, tol);
    case Allen::MetBy: return allenViolation(Allen::Meets, b, a, tol);
    case Allen::OverlappedBy: return allenViolation(Allen::Overlaps, b, a, tol);
    case Allen::Contains: return allenViolation(Allen::During, b, a, tol);
    case Allen::StartedBy: return allenViolation(Allen::Starts, b, a, tol);
    case Allen::FinishedBy: return allenViolation(Allen::Finishes, b, a, tol);
  }
  return 1e9;
}

}  // namespace ppd::ev
