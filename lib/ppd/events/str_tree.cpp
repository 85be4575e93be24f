#include "ppd/events/str_tree.hpp"

#include "json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ppd::ev {

namespace {

constexpr double kAbsent = 1e300;
constexpr double kExists = -1.0;  // "Longer than -1 s": the sub-event occurs at all

int slotCount() { return int(vocabulary().size()) + 1; }

// Every relational test, in the canonical order that breaks ties in gain.
const std::vector<Predicate>& relationTests() {
  static const std::vector<Predicate> tests = [] {
    std::vector<Predicate> t;
    const int n = int(vocabulary().size());
    for (int a = kAnchorSlot; a < n; a++)
      for (int b = a + 1; b < n; b++)
        for (int r = 0; r < kAllenCount; r++) {
          Predicate p;
          p.kind = Predicate::Kind::Relation;
          p.a = a;
          p.b = b;
          p.relation = Allen(r);
          t.push_back(p);
        }
    return t;
  }();
  return tests;
}

std::size_t relationIndex(int a, int b, Allen r) {
  // Pairs (a, b), a < b, over slots -1..n-1, in the order of relationTests().
  const int n = int(vocabulary().size());
  std::size_t pairs = 0;
  for (int x = kAnchorSlot; x < a; x++) pairs += std::size_t(n - 1 - x);
  pairs += std::size_t(b - a - 1);
  return pairs * kAllenCount + std::size_t(r);
}

std::string slotName(int s) {
  return s == kAnchorSlot ? "anchor" : vocabulary()[std::size_t(s)].name;
}

int slotFromName(const std::string& n) {
  if (n == "anchor") return kAnchorSlot;
  const int k = subEventIndex(n);
  if (k < 0) throw std::runtime_error("unknown sub-event \"" + n + "\" in a tree");
  return k;
}

template <class F>
void forSlot(const Example& e, int slot, F f) {
  if (slot == kAnchorSlot) {
    f(e.anchor);
    return;
  }
  for (const SubEventInterval& s : e.context)
    if (s.type == slot) f(s);
}

}  // namespace

bool Predicate::operator==(const Predicate& o) const {
  if (kind != o.kind || a != o.a) return false;
  if (kind == Kind::Relation) return b == o.b && relation == o.relation;
  return threshold == o.threshold;
}

std::string Predicate::describe() const {
  std::ostringstream s;
  switch (kind) {
    case Kind::Longer:
      if (threshold == kExists) s << "some " << slotName(a);
      else s << slotName(a) << " longer than " << threshold << " s";
      break;
    case Kind::Shorter: s << slotName(a) << " shorter than " << threshold << " s"; break;
    case Kind::Relation: s << slotName(a) << " " << allenName(relation) << " " << slotName(b); break;
  }
  return s.str();
}

Binding bind(const Predicate& p, const Example& e, double tol) {
  Binding best;
  if (p.kind != Predicate::Kind::Relation) {
    forSlot(e, p.a, [&](const SubEventInterval& s) {
      const double d = s.end - s.start;
      // Signed margin: positive inside the test, minus the violation outside.
      const double m = p.kind == Predicate::Kind::Longer
                           ? (d > p.threshold ? d - p.threshold : -(p.threshold - d + 1e-9))
                           : (d < p.threshold ? p.threshold - d : -(d - p.threshold + 1e-9));
      if (best.a == nullptr || m > best.margin) best = {m > 0 ? 0.0 : -m, m, &s, nullptr};
    });
  } else {
    forSlot(e, p.a, [&](const SubEventInterval& x) {
      forSlot(e, p.b, [&](const SubEventInterval& y) {
        if (x.actor && y.actor && x.actor != y.actor) return;  // two tracks: the same one
        double m = allenMargin(p.relation, x.interval(), y.interval(), tol);
        if (m == 0) m = 1e-12;  // on the boundary, inside
        if (best.a == nullptr || m > best.margin) best = {m > 0 ? 0.0 : -m, m, &x, &y};
      });
    });
  }
  if (best.a && best.margin < 0) best.margin = 0;
  return best;
}

double entropy(int pos, int neg) {
  const double n = pos + neg;
  if (pos == 0 || neg == 0) return 0.0;
  const double p1 = pos / n, p0 = neg / n;
  return -p0 * std::log2(p0) - p1 * std::log2(p1);
}

double informationGain(int pt, int nt, int pf, int nf) {
  const double n = pt + nt + pf + nf;
  if (n == 0) return 0.0;
  return entropy(pt + pf, nt + nf) - (pt + nt) / n * entropy(pt, nt) - (pf + nf) / n * entropy(pf, nf);
}

// ---------------------------------------------------------------------------

StrTree::StrTree(const StrTree& o)
    : settings_(o.settings_), examples_(o.examples_), features_(o.features_),
      root_(o.root_ ? clone(*o.root_) : nullptr), total_pos_(o.total_pos_), total_neg_(o.total_neg_) {}

StrTree& StrTree::operator=(const StrTree& o) {
  if (this != &o) {
    StrTree c(o);
    *this = std::move(c);
  }
  return *this;
}

std::unique_ptr<StrTree::Node> StrTree::clone(const Node& n) {
  auto c = std::make_unique<Node>();
  c->leaf = n.leaf;
  c->test = n.test;
  c->ids = n.ids;
  c->pos = n.pos;
  c->neg = n.neg;
  c->stale = n.stale;
  if (n.yes) c->yes = clone(*n.yes);
  if (n.no) c->no = clone(*n.no);
  return c;
}

StrTree::Features StrTree::featuresOf(const Example& e) const {
  Features f;
  const auto& rel = relationTests();
  f.relations.resize(rel.size());
  for (std::size_t i = 0; i < rel.size(); i++)
    f.relations[i] = bind(rel[i], e, settings_.tolerance).violation <= 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.longest.assign(std::size_t(slotCount()), nan);
  f.shortest.assign(std::size_t(slotCount()), nan);
  for (int s = kAnchorSlot; s + 1 < slotCount(); s++)
    forSlot(e, s, [&](const SubEventInterval& x) {
      double& lo = f.shortest[std::size_t(s + 1)];
      double& hi = f.longest[std::size_t(s + 1)];
      const double d = x.end - x.start;
      if (std::isnan(hi) || d > hi) hi = d;
      if (std::isnan(lo) || d < lo) lo = d;
    });
  return f;
}

bool StrTree::holds(const Predicate& p, int id) const {
  const Features& f = features_[std::size_t(id)];
  switch (p.kind) {
    case Predicate::Kind::Relation: return f.relations[relationIndex(p.a, p.b, p.relation)] != 0;
    case Predicate::Kind::Longer: {
      const double v = f.longest[std::size_t(p.a + 1)];
      return !std::isnan(v) && v > p.threshold;
    }
    case Predicate::Kind::Shorter: {
      const double v = f.shortest[std::size_t(p.a + 1)];
      return !std::isnan(v) && v < p.threshold;
    }
  }
  return false;
}

std::optional<Predicate> StrTree::bestTest(const std::vector<int>& ids) const {
  int P = 0, N = 0;
  for (int id : ids) (examples_[std::size_t(id)].positive ? P : N)++;
  if (P == 0 || N == 0) return std::nullopt;
  // Every test with the best gain; a test must separate something.
  std::vector<Predicate> best;
  double best_gain = 1e-12;
  auto consider = [&](const Predicate& p, int pt, int nt) {
    const double g = informationGain(pt, nt, P - pt, N - nt);
    if (g > best_gain + 1e-12) {
      best_gain = g;
      best.clear();
    }
    if (g >= best_gain - 1e-12 && g > 1e-12) best.push_back(p);
  };
  const auto& rel = relationTests();
  std::vector<int> pt(rel.size(), 0), nt(rel.size(), 0);
  for (int id : ids) {  // example-major: each example's tests lie together
    const std::vector<uint8_t>& r = features_[std::size_t(id)].relations;
    std::vector<int>& c = examples_[std::size_t(id)].positive ? pt : nt;
    for (std::size_t i = 0; i < r.size(); i++) c[i] += r[i];
  }
  for (std::size_t i = 0; i < rel.size(); i++) consider(rel[i], pt[i], nt[i]);
  // Durations: thresholds halfway between the values seen at this node, so
  // that they depend on the node's examples only (and ITI stays exact).
  std::vector<std::pair<double, bool>> vals;
  for (int s = kAnchorSlot; s + 1 < slotCount(); s++) {
    for (int k = 0; k < 2; k++) {
      const bool longer = k == 0;
      vals.clear();
      for (int id : ids) {
        const Features& f = features_[std::size_t(id)];
        const double v = (longer ? f.longest : f.shortest)[std::size_t(s + 1)];
        if (!std::isnan(v)) vals.emplace_back(v, examples_[std::size_t(id)].positive);
      }
      if (vals.empty()) continue;
      std::sort(vals.begin(), vals.end());
      int vp = 0, vn = 0;
      for (auto& v : vals) (v.second ? vp : vn)++;
      Predicate p;
      p.kind = longer ? Predicate::Kind::Longer : Predicate::Kind::Shorter;
      p.a = s;
      if (longer) {
        p.threshold = kExists;
        consider(p, vp, vn);
      }
      int cp = 0, cn = 0;  // values at or below the current one
      for (std::size_t i = 0; i + 1 < vals.size(); i++) {
        (vals[i].second ? cp : cn)++;
        if (vals[i + 1].first == vals[i].first) continue;
        p.threshold = 0.5 * (vals[i].first + vals[i + 1].first);
        if (longer) consider(p, vp - cp, vn - cn);
        else consider(p, cp, cn);
      }
    }
  }
  if (best.empty()) return std::nullopt;
  if (best.size() == 1) return best.front();
  // Of equally good tests, the one the node's examples are farthest from
  // flipping (the smallest margin or violation, in seconds, is largest):
  // noise in the intervals is least likely to send an example the wrong way.
  std::size_t pick = 0;
  double pick_margin = -1;
  for (std::size_t k = 0; k < best.size(); k++) {
    double m = 1e300;
    for (int id : ids) {
      const Binding b = bind(best[k], examples_[std::size_t(id)], settings_.tolerance);
      if (!b.a) continue;  // the sub-event is absent: that is not near the boundary
      m = std::min(m, b.violation > 0 ? b.violation : b.margin);
    }
    if (m > pick_margin) {
      pick_margin = m;
      pick = k;
    }
  }
  return best[pick];
}

void StrTree::split(Node& n, const Predicate& p) {
  n.leaf = false;
  n.test = p;
  n.yes = std::make_unique<Node>();
  n.no = std::make_unique<Node>();
  for (int id : n.ids) {
    Node& c = holds(p, id) ? *n.yes : *n.no;
    c.ids.push_back(id);
    (examples_[std::size_t(id)].positive ? c.pos : c.neg)++;
  }
}

// Installs test p at n keeping every example where it was: p is first made
// the test of both children (recursively), then the two levels swap.
void StrTree::transpose(Node& n, const Predicate& p) {
  for (Node* c : {n.yes.get(), n.no.get()}) {
    if (c->leaf) split(*c, p);
    else if (!(c->test == p)) transpose(*c, p);
  }
  const Predicate old = n.test;
  std::unique_ptr<Node> a1 = std::move(n.yes->yes), a2 = std::move(n.yes->no);
  std::unique_ptr<Node> b1 = std::move(n.no->yes), b2 = std::move(n.no->no);
  auto rebuild = [&](Node& c, std::unique_ptr<Node> y, std::unique_ptr<Node> x) {
    c.leaf = false;
    c.test = old;
    c.ids = y->ids;
    c.ids.insert(c.ids.end(), x->ids.begin(), x->ids.end());
    c.pos = y->pos + x->pos;
    c.neg = y->neg + x->neg;
    c.stale = true;
    c.yes = std::move(y);
    c.no = std::move(x);
  };
  rebuild(*n.yes, std::move(a1), std::move(b1));
  rebuild(*n.no, std::move(a2), std::move(b2));
  n.test = p;
}

void StrTree::revise(Node& n) {
  if (n.stale) {
    n.stale = false;
    const std::optional<Predicate> best = bestTest(n.ids);
    if (!best) {
      n.leaf = true;
      n.yes.reset();
      n.no.reset();
      return;
    }
    if (n.leaf) split(n, *best);
    else if (!(n.test == *best)) transpose(n, *best);
  }
  if (!n.leaf) {
    revise(*n.yes);
    revise(*n.no);
  }
}

void StrTree::grow(Node& n) {
  n.stale = false;
  const std::optional<Predicate> best = bestTest(n.ids);
  if (!best) return;
  split(n, *best);
  grow(*n.yes);
  grow(*n.no);
}

void StrTree::add(Example e) {
  const int id = int(examples_.size());
  (e.positive ? total_pos_ : total_neg_)++;
  examples_.push_back(std::move(e));
  features_.push_back(featuresOf(examples_.back()));
  if (!root_) root_ = std::make_unique<Node>();
  Node* n = root_.get();
  for (;;) {
    n->ids.push_back(id);
    (examples_[std::size_t(id)].positive ? n->pos : n->neg)++;
    n->stale = true;
    if (n->leaf) break;
    n = holds(n->test, id) ? n->yes.get() : n->no.get();
  }
  revise(*root_);
}

StrTree StrTree::batch(std::vector<Example> examples, TreeSettings s) {
  StrTree t(s);
  t.root_ = std::make_unique<Node>();
  for (Example& e : examples) {
    const int id = int(t.examples_.size());
    (e.positive ? t.total_pos_ : t.total_neg_)++;
    (e.positive ? t.root_->pos : t.root_->neg)++;
    t.root_->ids.push_back(id);
    t.examples_.push_back(std::move(e));
    t.features_.push_back(t.featuresOf(t.examples_.back()));
  }
  t.grow(*t.root_);
  return t;
}

double StrTree::posterior(const Node& leaf) const {
  // Equation 9, with the class fractions of the whole training set: a leaf
  // reached by 1 of 5 positives and 1 of 100 negatives leans positive.
  const double p1 = total_pos_ ? double(leaf.pos) / total_pos_ : 0.0;
  const double p0 = total_neg_ ? double(leaf.neg) / total_neg_ : 0.0;
  return p0 + p1 > 0 ? p1 / (p0 + p1) : 0.0;
}

bool StrTree::decide(const Example& e, std::vector<const SubEventInterval*>* used) const {
  if (!root_) return false;
  const Node* n = root_.get();
  while (!n->leaf) {
    const Binding b = bind(n->test, e, settings_.tolerance);
    const bool ok = b.violation <= 0.0;
    if (ok && used) {
      if (b.a) used->push_back(b.a);
      if (b.b) used->push_back(b.b);
    }
    n = ok ? n->yes.get() : n->no.get();
  }
  return posterior(*n) > 0.5;
}

// Equation 12, read symmetrically: the test holds with probability
// 0.5 exp(-d) when the closest interval set misses it by d (equation 11's
// distance, in units of interval_scale), and 1 - 0.5 exp(-m) when the best one
// is m inside it; the left child is weighted by that, the right by the rest.
// (Read literally, a test that fails on the detected intervals would send
// nothing right.) An unseen sub-event fails for certain.
double StrTree::fValue(const Node& n, const Example& e) const {
  if (n.leaf) return posterior(n);  // equation 13
  const Binding b = bind(n.test, e, settings_.tolerance);
  const double tau = settings_.interval_scale;
  double p;
  if (!b.a) p = 0.0;  // the sub-event was not seen at all
  else if (b.violation > 0.0) p = 0.5 * std::exp(-b.violation / tau);
  else p = 1.0 - 0.5 * std::exp(-b.margin / tau);
  return p * fValue(*n.yes, e) + (1.0 - p) * fValue(*n.no, e);
}

double StrTree::probability(const Example& e) const { return root_ ? fValue(*root_, e) : 0.0; }

bool StrTree::sameAs(const StrTree& o) const {
  std::function<bool(const Node*, const Node*)> eq = [&](const Node* a, const Node* b) {
    if (!a || !b) return a == b;
    if (a->leaf != b->leaf || a->pos != b->pos || a->neg != b->neg) return false;
    if (a->leaf) return true;
    return a->test == b->test && eq(a->yes.get(), b->yes.get()) && eq(a->no.get(), b->no.get());
  };
  return eq(root_.get(), o.root_.get());
}

std::size_t StrTree::nodes() const {
  std::function<std::size_t(const Node*)> count = [&](const Node* n) -> std::size_t {
    return n ? 1 + (n->leaf ? 0 : count(n->yes.get()) + count(n->no.get())) : 0;
  };
  return count(root_.get());
}

std::string StrTree::describe() const {
  std::ostringstream s;
  std::function<void(const Node&, int)> walk = [&](const Node& n, int depth) {
    s << std::string(std::size_t(2 * depth), ' ');
    if (n.leaf) {
      s << "leaf +" << n.pos << " -" << n.neg << " P=" << posterior(n) << "\n";
      return;
    }
    s << n.test.describe() << "?\n";
    walk(*n.yes, depth + 1);
    walk(*n.no, depth + 1);
  };
  if (root_) walk(*root_, 0);
  return s.str();
}

// ---------------------------------------------------------------------------

Json intervalToJson(const SubEventInterval& s) {
  Json j = Json::object();
  j["type"] = Json(vocabulary()[std::size_t(s.type)].name);
  if (s.actor) {
    j["actor"] = Json((long long)s.actor);
    j["class"] = Json(objectClassName(s.actor_class));
  }
  j["start"] = Json(s.start);
  j["end"] = Json(s.end);
  j["confidence"] = Json(s.confidence);
  return j;
}

namespace {
using fields::need;
using fields::number;
using fields::text;
ObjectClass classFromName(const std::string& n) {
  ObjectClass c;
  if (!objectClassFromName(n, c)) throw std::runtime_error("unknown object class \"" + n + "\"");
  return c;
}
}  // namespace

SubEventInterval intervalFromJson(const Json& j) {
  SubEventInterval s;
  const std::string type = text(j, "type");
  s.type = subEventIndex(type);
  if (s.type < 0) throw std::runtime_error("unknown sub-event \"" + type + "\"");
  if (const Json* a = j.find("actor")) {
    if (!a->isNumber() || a->asNumber() < 1) throw std::runtime_error("bad actor id");
    s.actor = uint64_t(a->asNumber());
    s.actor_class = classFromName(text(j, "class"));
  }
  s.start = number(j, "start");
  s.end = number(j, "end");
  if (!(s.end >= s.start)) throw std::runtime_error("an interval ends before it starts");
  s.confidence = number(j, "confidence");
  return s;
}

namespace {

Json predicateToJson(const Predicate& p) {
  Json j = Json::object();
  j["kind"] = Json(p.kind == Predicate::Kind::Relation ? "relation"
                   : p.kind == Predicate::Kind::Longer ? "longer" : "shorter");
  j["a"] = Json(slotName(p.a));
  if (p.kind == Predicate::Kind::Relation) {
    j["relation"] = Json(allenName(p.relation));
    j["b"] = Json(slotName(p.b));
  } else {
    j["threshold"] = Json(p.threshold);
  }
  return j;
}

Predicate predicateFromJson(const Json& j) {
  Predicate p;
  const std::string kind = text(j, "kind");
  p.a = slotFromName(text(j, "a"));
  if (kind == "relation") {
    p.kind = Predicate::Kind::Relation;
    p.b = slotFromName(text(j, "b"));
    if (p.b <= p.a) throw std::runtime_error("a relation's slots are out of order");
    const auto r = allenFromName(text(j, "relation"));
    if (!r) throw std::runtime_error("unknown relation \"" + text(j, "relation") + "\"");
    p.relation = *r;
  } else if (kind == "longer" || kind == "shorter") {
    p.kind = kind == "longer" ? Predicate::Kind::Longer : Predicate::Kind::Shorter;
    p.threshold = number(j, "threshold");
  } else {
    throw std::runtime_error("unknown test kind \"" + kind + "\"");
  }
  return p;
}

}  // namespace

Json StrTree::toJson() const {
  Json j = Json::object();
  Json ex = Json::array();
  for (const Example& e : examples_) {
    Json x = Json::object();
    x["positive"] = Json(e.positive);
    x["anchor"] = intervalToJson(e.anchor);
    Json c = Json::array();
    for (const SubEventInterval& s : e.context) c.push(intervalToJson(s));
    x["context"] = std::move(c);
    ex.push(std::move(x));
  }
  j["examples"] = std::move(ex);
  std::function<Json(const Node&)> node = [&](const Node& n) {
    Json o = Json::object();
    if (n.leaf) {
      o["leaf"] = Json(true);
      return o;
    }
    o["test"] = predicateToJson(n.test);
    o["yes"] = node(*n.yes);
    o["no"] = node(*n.no);
    return o;
  };
  j["root"] = root_ ? node(*root_) : Json();
  return j;
}

StrTree StrTree::fromJson(const Json& j, TreeSettings s) {
  StrTree t(s);
  const Json& ex = need(j, "examples");
  if (!ex.isArray()) throw std::runtime_error("\"examples\" is not an array");
  for (const Json& x : ex.asArray()) {
    Example e;
    const Json& pos = need(x, "positive");
    if (!pos.isBool()) throw std::runtime_error("\"positive\" is not a boolean");
    e.positive = pos.asBool();
    e.anchor = intervalFromJson(need(x, "anchor"));
    const Json& c = need(x, "context");
    if (!c.isArray()) throw std::runtime_error("\"context\" is not an array");
    for (const Json& i : c.asArray()) e.context.push_back(intervalFromJson(i));
    (e.positive ? t.total_pos_ : t.total_neg_)++;
    t.examples_.push_back(std::move(e));
    t.features_.push_back(t.featuresOf(t.examples_.back()));
  }
  const Json& root = need(j, "root");
  if (root.isNull()) {
    if (!t.examples_.empty()) throw std::runtime_error("a tree with examples has no root");
    return t;
  }
  std::function<std::unique_ptr<Node>(const Json&, int)> node = [&](const Json& o, int depth) {
    if (depth > 200) throw std::runtime_error("the tree is too deep");
    auto n = std::make_unique<Node>();
    n->stale = false;
    if (const Json* l = o.find("leaf"); l && l->isBool() && l->asBool()) return n;
    n->leaf = false;
    n->test = predicateFromJson(need(o, "test"));
    n->yes = node(need(o, "yes"), depth + 1);
    n->no = node(need(o, "no"), depth + 1);
    return n;
  };
  t.root_ = node(root, 0);
  for (int id = 0; id < int(t.examples_.size()); id++) {
    Node* n = t.root_.get();
    for (;;) {
      n->ids.push_back(id);
      (t.examples_[std::size_t(id)].positive ? n->pos : n->neg)++;
      if (n->leaf) break;
      n = t.holds(n->test, id) ? n->yes.get() : n->no.get();
    }
  }
  return t;
}

}  // namespace ppd::ev
