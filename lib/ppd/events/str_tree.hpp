// Spatio-temporal relationship (STR) decision trees (paper section 7.2): binary
// trees whose nodes test the sub-event intervals around a candidate interval
// (the "anchor"): a sub-event lasting longer or shorter than a threshold, or
// one of Allen's relations between two sub-events. Learned greedily by
// information gain (equations 6-7), incrementally with Utgoff's ITI: every
// node keeps its examples, an added example updates the statistics on its
// path, and where another test has become the best, tree transposition pulls
// it up, so the tree after N examples is the batch tree on those N.
// Probabilistic detection (section 7.3) evaluates the same tree with equations
// 8-13.
#pragma once

#include "ppd/events/subevents.hpp"
#include "ppd/json.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ppd::ev {

// A training or test case: the candidate interval and the sub-event intervals
// around it (the anchor itself not among them).
struct Example {
  SubEventInterval anchor;
  std::vector<SubEventInterval> context;
  bool positive = false;
};

// Slots name what a predicate looks at: the anchor, or a vocabulary sub-event.
constexpr int kAnchorSlot = -1;

struct Predicate {
  enum class Kind { Longer, Shorter, Relation };
  Kind kind = Kind::Relation;
  int a = kAnchorSlot, b = 0;  // slots; b only for relations
  Allen relation = Allen::Equals;
  double threshold = 0;        // s, for Longer and Shorter
  bool operator==(const Predicate& o) const;
  std::string describe() const;
};

struct TreeSettings {
  double tolerance = 0.3;       // s: endpoints this close count as equal
  double interval_scale = 0.5;  // s: the distance unit of equation 11
};

// What makes a predicate hold on an example, and how far it is from holding.
// "Some interval of slot a (and one of b) satisfies it"; intervals of two
// tracks' sub-events must be of the same track. `used` returns the intervals
// that came closest (nullptr for the anchor or when none exists).
struct Binding {
  double violation = 1e300;  // s; 0 when it holds; huge when a slot is empty
  double margin = 0;         // s, when it holds: how far inside the best binding is
  const SubEventInterval* a = nullptr;
  const SubEventInterval* b = nullptr;
};
Binding bind(const Predicate& p, const Example& e, double tolerance);

class StrTree {
 public:
  StrTree() = default;
  explicit StrTree(TreeSettings s) : settings_(s) {}
  StrTree(const StrTree& o);
  StrTree& operator=(const StrTree& o);
  StrTree(StrTree&&) = default;
  StrTree& operator=(StrTree&&) = default;

  // ITI: adds one example and revises the tree.
  void add(Example e);
  // The tree greedy induction grows on these examples at once.
  static StrTree batch(std::vector<Example> examples, TreeSettings s = {});

  // Deterministic: the leaf the hard tests lead to says yes (posterior > 0.5).
  bool decide(const Example& e, std::vector<const SubEventInterval*>* used = nullptr) const;
  // P(event | video), equations 8-13.
  double probability(const Example& e) const;

  bool sameAs(const StrTree& o) const;  // same tests and leaf counts everywhere
  std::size_t nodes() const;
  std::string describe() const;
  const std::vector<Example>& examples() const { return examples_; }
  const TreeSettings& settings() const { return settings_; }

  // The examples and the tree; reading rebuilds the node statistics by
  // dropping the examples down the stored tree, so ITI can go on.
  Json toJson() const;
  static StrTree fromJson(const Json& j, TreeSettings s);

 private:
  struct Node {
    bool leaf = true;
    Predicate test;
    std::unique_ptr<Node> yes, no;
    std::vector<int> ids;
    int pos = 0, neg = 0;
    bool stale = true;
  };
  struct Features {  // an example's tests, precomputed for learning
    std::vector<uint8_t> relations;
    std::vector<double> longest, shortest;  // per slot; NaN when absent
  };
  Features featuresOf(const Example& e) const;
  bool holds(const Predicate& p, int id) const;
  std::optional<Predicate> bestTest(const std::vector<int>& ids) const;
  void split(Node& n, const Predicate& p);
  void transpose(Node& n, const Predicate& p);
  void revise(Node& n);
  void grow(Node& n);
  double posterior(const Node& leaf) const;
  double fValue(const Node& n, const Example& e) const;
  static std::unique_ptr<Node> clone(const Node& n);

  TreeSettings settings_;
  std::vector<Example> examples_;
  std::vector<Features> features_;
  std::unique_ptr<Node> root_;
  int total_pos_ = 0, total_neg_ = 0;
};

// Entropy of a two-class set (equation 7) and the gain of a split (equation 6).
double entropy(int pos, int neg);
double informationGain(int pos_true, int neg_true, int pos_false, int neg_false);

Json intervalToJson(const SubEventInterval& s);
SubEventInterval intervalFromJson(const Json& j);

}  // namespace ppd::ev
