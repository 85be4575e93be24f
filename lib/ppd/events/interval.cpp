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
// Strict: at exactly tol apart the endpoints are equal, not ordered, so that
// one relation holds.
double lessBy(double x, double y, double tol) { return y - x > tol ? 0.0 : tol - (y - x) + 1e-9; }
double equalBy(double x, double y, double tol) { return std::max(0.0, std::abs(x - y) - tol); }

}  // namespace

const char* allenName(Allen r) { return kNames[std::size_t(r)]; }

std::optional<Allen> allenFromName(const std::string& name) {
  for (int i = 0; i < kAllenCount; i++)
    if (name == kNames[std::size_t(i)]) return Allen(i);
  return std::nullopt;
}

namespace {

// A relation as its endpoint conditions: "x < y" (less) or "x = y".
struct Condition {
  bool less;
  double x, y;
};

int conditions(Allen r, const Interval& a, const Interval& b, Condition* c) {
  switch (r) {
    case Allen::Before: c[0] = {true, a.end, b.start}; return 1;
    case Allen::Meets: c[0] = {false, a.end, b.start}; return 1;
    case Allen::Overlaps:
      c[0] = {true, a.start, b.start};
      c[1] = {true, b.start, a.end};
      c[2] = {true, a.end, b.end};
      return 3;
    case Allen::During:
      c[0] = {true, b.start, a.start};
      c[1] = {true, a.end, b.end};
      return 2;
    case Allen::Starts:
      c[0] = {false, a.start, b.start};
      c[1] = {true, a.end, b.end};
      return 2;
    case Allen::Finishes:
      c[0] = {false, a.end, b.end};
      c[1] = {true, b.start, a.start};
      return 2;
    case Allen::Equals:
      c[0] = {false, a.start, b.start};
      c[1] = {false, a.end, b.end};
      return 2;
    case Allen::After: return conditions(Allen::Before, b, a, c);
    case Allen::MetBy: return conditions(Allen::Meets, b, a, c);
    case Allen::OverlappedBy: return conditions(Allen::Overlaps, b, a, c);
    case Allen::Contains: return conditions(Allen::During, b, a, c);
    case Allen::StartedBy: return conditions(Allen::Starts, b, a, c);
    case Allen::FinishedBy: return conditions(Allen::Finishes, b, a, c);
  }
  return 0;
}

}  // namespace

double allenViolation(Allen r, const Interval& a, const Interval& b, double tol) {
  Condition c[3];
  const int n = conditions(r, a, b, c);
  double v = 0;
  for (int i = 0; i < n; i++) v += c[i].less ? lessBy(c[i].x, c[i].y, tol) : equalBy(c[i].x, c[i].y, tol);
  return v;
}

double allenMargin(Allen r, const Interval& a, const Interval& b, double tol) {
  const double v = allenViolation(r, a, b, tol);
  if (v > 0) return -v;
  Condition c[3];
  const int n = conditions(r, a, b, c);
  double m = 1e300;
  for (int i = 0; i < n; i++)
    m = std::min(m, c[i].less ? (c[i].y - c[i].x) - tol : tol - std::abs(c[i].x - c[i].y));
  return m;
}

}  // namespace ppd::ev
