// Time intervals and Allen's thirteen relations between them, with a
// tolerance: detected intervals are frame-quantised and noisy, so two
// endpoints within `tol` seconds count as equal (else meets, starts, finishes
// and equals would almost never hold).
#pragma once

#include <array>
#include <optional>
#include <string>

namespace ppd::ev {

struct Interval {
  double start = 0, end = 0;  // seconds, start <= end
  double duration() const { return end - start; }
};

// Intersection over union; 0 for disjoint intervals. Zero-length intervals
// count as one frame-less point: equal points give 1.
double iou(const Interval& a, const Interval& b);
// The fraction of `truth` covered by `detected`.
double coverage(const Interval& detected, const Interval& truth);

// Allen's relations of a to b; the last six are the inverses of the first six.
enum class Allen {
  Before, Meets, Overlaps, During, Starts, Finishes, Equals,
  After, MetBy, OverlappedBy, Contains, StartedBy, FinishedBy,
};
constexpr int kAllenCount = 13;
const char* allenName(Allen r);
std::optional<Allen> allenFromName(const std::string& name);

// How far (seconds, summed over the endpoints) a and b are from satisfying
// `r`: 0 when it holds. With tolerance, "x = y" is |x - y| <= tol and "x < y"
// is y - x > tol, so exactly one relation holds for two intervals longer than
// 2 tol. The sum bounds the smallest endpoint shift that makes r hold; the
// probabilistic trees use it as the distance of equation 11.
double allenViolation(Allen r, const Interval& a, const Interval& b, double tol);
// How far inside the relation a and b are: the smallest slack of its
// conditions (>= 0) when it holds, else minus allenViolation().
double allenMargin(Allen r, const Interval& a, const Interval& b, double tol);
inline bool allenHolds(Allen r, const Interval& a, const Interval& b, double tol) {
  return allenViolation(r, a, b, tol) <= 0.0;
}

}  // namespace ppd::ev
