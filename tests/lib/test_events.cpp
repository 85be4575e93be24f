// The event recogniser's pieces: Allen relations with tolerance, information
// gain, ITI against batch induction, a sub-event classifier on a toy case, the
// probabilistic recursion on a hand-built tree, the model file, and the online
// recogniser against the offline one.
#include "ppd/events/definitions.hpp"
#include "ppd/events/evaluation.hpp"
#include "ppd/events/recogniser.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/sim/scenario.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

using namespace ppd;
using namespace ppd::ev;

namespace {

std::string scenario(const std::string& name) { return test::sourceRoot() + "/scenarios/" + name + ".json"; }

SubEventInterval iv(const char* type, double s, double e, uint64_t actor = 0) {
  SubEventInterval x;
  x.type = subEventIndex(type);
  x.actor = actor;
  x.actor_class = actor ? ObjectClass::Vehicle : ObjectClass::None;
  x.start = s;
  x.end = e;
  x.confidence = 0.9;
  return x;
}

// A side-by-side classifier taught cars 2.5-4.5 m to the left, level, as
// positives, and cars 10-60 m ahead in our lane as negatives.
SubEventModel sideBySideModel() {
  SubEventModel m;
  const int side = subEventIndex("side-by-side");
  std::vector<double> feat;
  sim::Random rng(5);
  for (int i = 0; i < 4000; i++) {  // half beside, half anywhere else
    const bool beside = i % 2 == 0;
    const TrackWindow w{ObjectClass::Vehicle, beside ? rng.uniform(-4.5, -2.5) : rng.uniform(-1, 1),
                        beside ? rng.uniform(-4, 4) : rng.uniform(10, 60), 0, rng.uniform(-3, 3)};
    windowFeatures(EgoWindow{10, 0, 0}, &w, feat);
    m.classifiers[std::size_t(side)].add(feat, beside);
  }
  return m;
}

// The side-by-side intervals `m` finds in 10 s at 30 fps and 10 m/s, with
// car 7 placed in frame i at time t by `place` (false: not in that frame).
std::vector<SubEventInterval> sideBySideIntervals(const SubEventModel& m,
                                                  const std::function<bool(int i, double t, TrackObs&)>& place) {
  std::vector<FrameObs> frames;
  for (int i = 0; i < 300; i++) {
    FrameObs f;
    f.index = i;
    f.t = i / 30.0;
    f.speed = 10;
    TrackObs t;
    t.id = 7;
    t.cls = ObjectClass::Vehicle;
    if (place(i, f.t, t)) f.tracks.push_back(t);
    frames.push_back(f);
  }
  std::vector<SubEventInterval> got;
  for (const SubEventInterval& s : detectSubEvents(m, frames))
    if (s.type == subEventIndex("side-by-side")) got.push_back(s);
  return got;
}

}  // namespace

TEST(Allen, ToleranceLetsNearlyEqualEndpointsMeet) {
  const Interval a{0, 2}, b{2.1, 4};
  EXPECT_TRUE(allenHolds(Allen::Meets, a, b, 0.2));
  EXPECT_FALSE(allenHolds(Allen::Before, a, b, 0.2));
  EXPECT_FALSE(allenHolds(Allen::Meets, a, b, 0.05));
  EXPECT_TRUE(allenHolds(Allen::Before, a, b, 0.05));
  EXPECT_NEAR(allenViolation(Allen::Meets, a, b, 0.05), 0.05, 1e-9);
  // Starts, finishes, equals within a frame or two.
  EXPECT_TRUE(allenHolds(Allen::Starts, {1.0, 2.0}, {1.1, 5.0}, 0.2));
  EXPECT_TRUE(allenHolds(Allen::Finishes, {3.0, 4.95}, {1.0, 5.0}, 0.2));
  EXPECT_TRUE(allenHolds(Allen::Equals, {1.0, 4.9}, {1.1, 5.0}, 0.2));
  EXPECT_TRUE(allenHolds(Allen::During, {2, 3}, {1, 5}, 0.2));
  EXPECT_TRUE(allenHolds(Allen::Overlaps, {1, 3}, {2, 5}, 0.2));
}

TEST(Allen, ExactlyOneRelationHoldsAndInversesAgree) {
  sim::Random rng(5);
  for (int n = 0; n < 2000; n++) {
    // Frame-quantised intervals longer than twice the tolerance.
    auto pick = [&] {
      const double s = std::round(rng.uniform(0, 10) * 10) / 10;
      return Interval{s, s + std::round(rng.uniform(0.5, 4) * 10) / 10};
    };
    const Interval a = pick(), b = pick();
    int holding = 0;
    for (int r = 0; r < kAllenCount; r++) {
      const bool h = allenHolds(Allen(r), a, b, 0.2);
      holding += h;
      const Allen inv = Allen(r < 6 ? r + 7 : r > 6 ? r - 7 : 6);
      EXPECT_EQ(h, allenHolds(inv, b, a, 0.2)) << allenName(Allen(r));
      EXPECT_EQ(h, allenMargin(Allen(r), a, b, 0.2) >= 0);
    }
    EXPECT_EQ(holding, 1) << a.start << "," << a.end << " vs " << b.start << "," << b.end;
  }
  for (int r = 0; r < kAllenCount; r++) EXPECT_EQ(allenFromName(allenName(Allen(r))), Allen(r));
}

TEST(Trees, InformationGainFollowsEquations6And7) {
  EXPECT_DOUBLE_EQ(entropy(5, 5), 1.0);
  EXPECT_DOUBLE_EQ(entropy(7, 0), 0.0);
  EXPECT_NEAR(entropy(1, 3), 0.811278, 1e-6);
  EXPECT_DOUBLE_EQ(informationGain(5, 0, 0, 5), 1.0);  // a perfect split
  EXPECT_DOUBLE_EQ(informationGain(2, 2, 3, 3), 0.0);  // one that tells nothing
  EXPECT_NEAR(informationGain(3, 1, 0, 4), entropy(3, 5) - 0.5 * entropy(3, 1), 1e-12);
}

namespace {

// A random example: sub-events around an anchor, labelled by a rule that
// needs two tests (the anchor long enough, and decelerating overlapping it),
// with some labels flipped so that trees have to be deeper.
Example randomExample(sim::Random& rng) {
  Example e;
  const double s = rng.uniform(0, 5);
  e.anchor = iv("stopped", s, s + rng.uniform(0.5, 6));
  const int n = 1 + rng.below(4);
  const char* types[] = {"decelerating", "accelerating", "pedestrian-in-front", "behind-car"};
  for (int i = 0; i < n; i++) {
    const double a = rng.uniform(-3, 10);
    const char* t = types[rng.below(4)];
    e.context.push_back(iv(t, a, a + rng.uniform(0.2, 5), std::string(t).find('-') != std::string::npos ? 7 : 0));
  }
  bool overlap = false;
  for (const SubEventInterval& c : e.context)
    overlap |= c.type == subEventIndex("decelerating") && c.start < e.anchor.start && c.end > e.anchor.start;
  e.positive = (e.anchor.end - e.anchor.start > 2.0 && overlap) != (rng.below(10) == 0);
  return e;
}

}  // namespace

TEST(Trees, ItiEqualsBatchAfterEveryOneOf30RandomExamples) {
  for (uint64_t seed = 1; seed <= 3; seed++) {
    sim::Random rng(seed);
    std::vector<Example> all;
    for (int i = 0; i < 30; i++) all.push_back(randomExample(rng));
    StrTree iti;
    std::vector<Example> seen;
    for (const Example& e : all) {
      iti.add(e);
      seen.push_back(e);
      const StrTree batch = StrTree::batch(seen);
      ASSERT_TRUE(iti.sameAs(batch)) << "seed " << seed << " after " << seen.size() << " examples\nITI:\n"
                                     << iti.describe() << "batch:\n" << batch.describe();
    }
    EXPECT_GT(iti.nodes(), 3u);  // the case needs more than one test
  }
}

TEST(Trees, LearnsTheRuleAndSurvivesJson) {
  sim::Random rng(9);
  StrTree t;
  for (int i = 0; i < 200; i++) t.add(randomExample(rng));
  int right = 0;
  sim::Random test_rng(99);
  for (int i = 0; i < 200; i++) {
    const Example e = randomExample(test_rng);
    right += t.decide(e) == e.positive;
  }
  EXPECT_GT(right, 140);  // 10 % of the labels are flipped, and the trees are not pruned
  const StrTree back = StrTree::fromJson(Json::parse(t.toJson().dump()), TreeSettings());
  EXPECT_TRUE(back.sameAs(t));
  // ITI goes on from a loaded tree as from the original.
  StrTree a = t, b = back;
  for (int i = 0; i < 20; i++) {
    const Example e = randomExample(rng);
    a.add(e);
    b.add(e);
  }
  EXPECT_TRUE(a.sameAs(b));
}

TEST(Trees, ProbabilisticRecursionOnAHandBuiltTree) {
  // Positives: the anchor lasts more than 2 s. The tree is one test at the
  // midpoint of 1.5 and 2.5 s, two pure leaves.
  std::vector<Example> ex;
  for (double d : {1.0, 1.5, 2.5, 3.0}) {
    Example e;
    e.anchor = iv("stopped", 0, d);
    e.positive = d > 2;
    ex.push_back(e);
  }
  TreeSettings s;
  s.interval_scale = 0.5;
  const StrTree t = StrTree::batch(ex, s);
  ASSERT_EQ(t.nodes(), 3u);
  auto p = [&](double d) {
    Example e;
    e.anchor = iv("stopped", 0, d);
    return t.probability(e);
  };
  // Equation 12 with leaf posteriors 1 and 0 (equation 9): the weight of the
  // left branch, 1 - exp(-m / 0.5) / 2 inside by m, exp(-d / 0.5) / 2 outside by d.
  EXPECT_NEAR(p(2.0 + 0.3), 1 - 0.5 * std::exp(-0.3 / 0.5), 1e-9);
  EXPECT_NEAR(p(2.0 - 0.2), 0.5 * std::exp(-0.2 / 0.5), 1e-6);
  EXPECT_NEAR(p(10), 1.0, 1e-6);
  EXPECT_NEAR(p(0.1), 0.5 * std::exp(-1.9 / 0.5), 1e-6);

  // Two levels: also needs a pedestrian in front overlapping the anchor.
  std::vector<Example> ex2;
  for (double d : {1.0, 3.0})
    for (bool ped : {false, true}) {
      Example e;
      e.anchor = iv("decelerating", 0, d);
      if (ped) e.context.push_back(iv("pedestrian-in-front", -1, 1.5 * d, 4));
      e.positive = d > 2 && ped;
      ex2.push_back(e);
    }
  const StrTree t2 = StrTree::batch(ex2, s);
  Example q;
  q.anchor = iv("decelerating", 0, 3.0);
  q.context.push_back(iv("pedestrian-in-front", -1, 4.5, 4));
  EXPECT_GT(t2.probability(q), 0.95);
  EXPECT_TRUE(t2.decide(q));
  q.context.clear();
  EXPECT_LT(t2.probability(q), 0.05);  // no pedestrian seen: the test fails for certain
  EXPECT_FALSE(t2.decide(q));
}

TEST(SubEvents, ClassifierLearnsAToyCase) {
  // "Slow": a window's mean speed below 4 m/s, whatever the acceleration,
  // from noisy labels.
  NaiveBayes c({featureIndex("speed"), featureIndex("accel")});
  sim::Random rng(3);
  std::vector<double> f;
  for (int i = 0; i < 4000; i++) {
    const EgoWindow w{rng.uniform(0, 20), rng.uniform(-2, 2), 0};
    windowFeatures(w, nullptr, f);
    c.add(f, (w.speed < 4) != (rng.below(20) == 0));
  }
  int right = 0;
  for (int i = 0; i < 1000; i++) {
    const EgoWindow w{rng.uniform(0, 20), rng.uniform(-2, 2), 0};
    windowFeatures(w, nullptr, f);
    right += (c.posterior(f) > 0.5) == (w.speed < 4);
  }
  EXPECT_GT(right, 980);
  const NaiveBayes back = NaiveBayes::fromJson(Json::parse(c.toJson().dump()), c.features());
  windowFeatures(EgoWindow{1.0, 0, 0}, nullptr, f);
  EXPECT_DOUBLE_EQ(back.posterior(f), c.posterior(f));
  EXPECT_GT(c.posterior(f), 0.9);
}

// A value outside everything the classifier was taught is no evidence
// either way: the posterior is the one the other features give.
TEST(SubEvents, AValueNoExampleHadIsNoEvidence) {
  NaiveBayes c({featureIndex("speed"), featureIndex("accel")});
  std::vector<double> f;
  // Few positives (slow), many negatives (fast), all at gentle accelerations.
  for (int i = 0; i < 50; i++) {
    windowFeatures(EgoWindow{1.0 + 0.02 * i, 0.1, 0}, nullptr, f);
    c.add(f, true);
  }
  for (int i = 0; i < 2000; i++) {
    windowFeatures(EgoWindow{10.0 + 0.005 * i, -0.1 + 0.0001 * i, 0}, nullptr, f);
    c.add(f, false);
  }
  NaiveBayes speed_only({featureIndex("speed")});
  for (int i = 0; i < 50; i++) {
    windowFeatures(EgoWindow{1.0 + 0.02 * i, 0.1, 0}, nullptr, f);
    speed_only.add(f, true);
  }
  for (int i = 0; i < 2000; i++) {
    windowFeatures(EgoWindow{10.0 + 0.005 * i, -0.1 + 0.0001 * i, 0}, nullptr, f);
    speed_only.add(f, false);
  }
  // A hard braking no example had: the answer is the speed's alone. Smoothed
  // as if seen, the empty bin counted 40 to 1 for the rare class.
  windowFeatures(EgoWindow{12.0, -6.0, 0}, nullptr, f);
  EXPECT_NEAR(c.posterior(f), speed_only.posterior(f), 1e-12);
  EXPECT_LT(c.posterior(f), 0.01);
}

TEST(SubEvents, DetectorTurnsPosteriorsIntoIntervals) {
  // A car that stands still from 3 s to 8 s, at 30 fps.
  SubEventModel m;
  std::vector<FrameObs> frames;
  for (int i = 0; i < 330; i++) {
    FrameObs f;
    f.index = i;
    f.t = i / 30.0;
    f.speed = f.t > 3 && f.t < 8 ? 0.0 : 10.0;
    frames.push_back(f);
  }
  std::vector<double> feat;
  for (const FrameObs& f : frames) {
    windowFeatures(EgoWindow{f.speed, 0, 0}, nullptr, feat);
    m.classifiers[std::size_t(subEventIndex("stopped"))].add(feat, f.speed < 0.3);
  }
  std::vector<SubEventInterval> got;
  for (const SubEventInterval& s : detectSubEvents(m, frames))
    if (s.type == subEventIndex("stopped")) got.push_back(s);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NEAR(got[0].start, 3.0, 0.3);
  EXPECT_NEAR(got[0].end, 8.0, 0.3);
  EXPECT_GT(got[0].confidence, 0.9);
}

TEST(SubEvents, ATrackMissedForAMomentKeepsItsInterval) {
  // A car side by side (3.5 m left, level) from 2 s to 8 s. From 4.3 s the
  // tracker puts it 40 m ahead in the ego's lane (a bad association), and
  // then either loses it from 4.6 to 5.3 s or goes on seeing it there. Only
  // the 0.3 s it was seen elsewhere count against the gap (0.5 s) when it is
  // lost, so the interval goes on; seen elsewhere for 1 s, it is two.
  const SubEventModel m = sideBySideModel();
  auto run = [&](bool lost) {
    return sideBySideIntervals(m, [&](int, double t, TrackObs& o) {
      if (!(t > 2 && t < 8) || (lost && t > 4.6 && t < 5.3)) return false;
      const bool elsewhere = t > 4.3 && t < 5.3;
      o.x = elsewhere ? 0.0 : -3.5;
      o.z = elsewhere ? 40.0 : 0.0;
      return true;
    });
  };
  const std::vector<SubEventInterval> lost = run(true), elsewhere = run(false);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_NEAR(lost[0].start, 2.0, 0.4);
  EXPECT_NEAR(lost[0].end, 8.0, 0.4);
  ASSERT_EQ(elsewhere.size(), 2u);
  EXPECT_NEAR(elsewhere[0].end, 4.3, 0.4);
  EXPECT_NEAR(elsewhere[1].start, 5.3, 0.4);
}

// ppdtrack gives a track NaN positions while it has no road position (a box
// cut by the frame, a filter not started): those frames are frames it was
// not seen, exactly. A NaN in the sliding window's sums stayed there, and
// the car was never passed by us again (held-out drive 102's overtaken).
TEST(SubEvents, FramesWithoutARoadPositionAreFramesNotSeen) {
  const SubEventModel m = sideBySideModel();
  auto run = [&](bool with_nan) {
    return sideBySideIntervals(m, [&](int i, double t, TrackObs& o) {
      const bool unplaced = i >= 90 && i < 93;  // 3.0-3.1 s
      if (!(t > 2 && t < 8) || (unplaced && !with_nan)) return false;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      o.x = unplaced ? nan : -3.5;
      o.z = unplaced ? nan : 0.0;
      o.vx = o.vz = unplaced ? nan : 0.0;
      return true;
    });
  };
  const std::vector<SubEventInterval> with_nan = run(true), without = run(false);
  ASSERT_EQ(without.size(), 1u);
  EXPECT_NEAR(without[0].end, 8.0, 0.4);
  ASSERT_EQ(with_nan.size(), without.size());
  EXPECT_DOUBLE_EQ(with_nan[0].start, without[0].start);
  EXPECT_DOUBLE_EQ(with_nan[0].end, without[0].end);
  EXPECT_DOUBLE_EQ(with_nan[0].confidence, without[0].confidence);
}

TEST(Model, ContextIsCutAtTheDecisionTime) {
  ContextSettings c;
  c.before = 5;
  c.after = 0.5;
  const SubEventInterval a = iv("decelerating", 10, 12);
  const std::vector<SubEventInterval> all = {a, iv("stopped", 11.5, 20), iv("accelerating", 13, 15),
                                             iv("behind-car", 0, 4, 3), iv("behind-car", 4, 6, 3)};
  const Example e = contextOf(all, a, c);
  ASSERT_EQ(e.context.size(), 2u);  // not the anchor, not what starts later, not what ended long before
  EXPECT_EQ(e.context[0].type, subEventIndex("stopped"));
  EXPECT_DOUBLE_EQ(e.context[0].end, 12.5);
  EXPECT_EQ(e.context[1].type, subEventIndex("behind-car"));
}

namespace {

// Sub-event classifiers from a few clips of a few scenarios, and the clips.
struct Fixture {
  SubEventModel sub;
  std::vector<Clip> clips;
  std::vector<ObservedClip> observed;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const NoiseModel noise;
    for (const char* s : {"sudden-stop-pedestrian", "normal-stop", "pedestrian-crossing", "sudden-stop-vehicle"})
      for (uint64_t seed = 101; seed <= 104; seed++) learnSubEvents(x.sub, observeScenario(scenario(s), seed, noise, 10));
    for (const char* s : {"sudden-stop-pedestrian", "normal-stop", "pedestrian-crossing", "sudden-stop-vehicle"})
      for (uint64_t seed = 1; seed <= 4; seed++) {
        x.observed.push_back(observeScenario(scenario(s), seed, noise, 10));
        x.clips.push_back(toClip(x.sub, x.observed.back()));
      }
    return x;
  }();
  return f;
}

}  // namespace

TEST(Model, LearnsSuddenStopsAndTheOnlineRecogniserAgrees) {
  const Fixture& f = fixture();
  const Model m = learnModel(f.sub, f.clips, {"sudden-stop-pedestrian", "sudden-stop-vehicle"}, true);
  ASSERT_EQ(m.events.size(), 2u);
  for (std::size_t i = 0; i < f.observed.size(); i++) {
    const ObservedClip& c = f.observed[i];
    EgoHistory ego;
    for (const FrameObs& o : c.frames) ego.push(o);
    std::vector<Detection> offline;
    for (const Detection& d : candidates(m, f.clips[i].intervals, &ego))
      if (d.confidence >= m.find(d.event)->threshold) offline.push_back(d);
    // Both check the events against their definitions at report time.
    offline = suppress(offline, m.context.join, &f.clips[i].world);
    Recogniser r(m);
    std::vector<Detection> online;
    for (const FrameObs& o : c.frames)
      for (Detection& d : r.push(o)) {
        // Reported within 2 s of the end of the event.
        EXPECT_LE(o.t - d.end, 2.0) << c.id;
        online.push_back(d);
      }
    for (Detection& d : r.finish()) online.push_back(d);
    online = latestReports(online);
    ASSERT_EQ(online.size(), offline.size()) << c.id;
    for (std::size_t k = 0; k < online.size(); k++) {
      EXPECT_EQ(online[k].event, offline[k].event);
      EXPECT_EQ(online[k].id, offline[k].id);
      EXPECT_DOUBLE_EQ(online[k].start, offline[k].start);
      EXPECT_DOUBLE_EQ(online[k].end, offline[k].end);
      EXPECT_DOUBLE_EQ(online[k].confidence, offline[k].confidence);
    }
    // The training clips' own events are found, with their context.
    for (const LabelledInterval& l : c.labels) {
      bool found = false;
      for (const Detection& d : online) {
        if (d.event != l.event || iou({d.start, d.end}, {l.start, l.end}) < 0.5) continue;
        found = true;
        EXPECT_EQ(d.cause, l.event == "sudden-stop-pedestrian" ? ObjectClass::Pedestrian : ObjectClass::Vehicle);
        EXPECT_FALSE(d.actors.empty());
        EXPECT_GT(d.peak_deceleration, 3.0);
        EXPECT_GT(d.stop_distance, 3.0);
        EXPECT_GT(d.mean_speed, 1.0);
      }
      EXPECT_TRUE(found) << c.id << " " << l.event;
    }
  }
}

TEST(Model, FileRoundTripsAndACorruptOneIsAClearError) {
  const Fixture& f = fixture();
  const Model m = learnModel(f.sub, f.clips, {"sudden-stop-pedestrian"}, false);
  const std::string path = testing::TempDir() + "/events-model.json";
  m.save(path);
  const Model back = Model::load(path);
  EXPECT_EQ(back.toJson(), m.toJson());
  ASSERT_EQ(back.events.size(), 1u);
  EXPECT_TRUE(back.events[0].tree.sameAs(m.events[0].tree));

  auto fails = [&](const std::string& text, const std::string& says) {
    std::ofstream(path, std::ios::binary) << text;
    try {
      Model::load(path);
      ADD_FAILURE() << "loaded: " << text.substr(0, 60);
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  const std::string good = m.toJson().dump();
  fails(good.substr(0, good.size() / 2), "not JSON");
  fails("{\"format\":\"something-else\"}", "not a ppd events model");
  fails("{\"format\":\"ppd-events-model\",\"version\":2}", "version 2");
  Json j = m.toJson();
  j["events"].asArray()[0]["anchor"] = Json("no-such-sub-event");
  fails(j.dump(), "unknown anchor sub-event");
  std::remove(path.c_str());
  EXPECT_THROW(Model::load(path), ModelError);
}

TEST(Evaluation, MatchingIsOneToOne) {
  auto det = [](double s, double e, double c) {
    Detection d;
    d.start = s;
    d.end = e;
    d.confidence = c;
    return d;
  };
  const std::vector<LabelledInterval> labels = {{"x", 0, 4}, {"x", 10, 12}};
  Counts c = match({det(0, 4, 0.9), det(0.5, 4, 0.8), det(20, 22, 0.7)}, labels, Overlap::IoU);
  EXPECT_EQ(c.tp, 1);
  EXPECT_EQ(c.fp, 2);
  EXPECT_EQ(c.fn, 1);
  // Covering most of a label counts by coverage even at a low IoU.
  c = match({det(9, 15, 0.9)}, labels, Overlap::IoU);
  EXPECT_EQ(c.tp, 0);
  c = match({det(9, 15, 0.9)}, labels, Overlap::Coverage);
  EXPECT_EQ(c.tp, 1);
}

// ---------------------------------------------------------------------------
// Checks at report time (definitions.hpp): for each rule, a trajectory where
// the event holds, and a near miss that breaks only that rule.

namespace {

// A car of a synthetic drive: constant world speed along the road, its
// lateral offset ramping from `x0` to `x1` over [change_at, change_at + change_for].
struct SynthCar {
  uint64_t id = 1;
  ObjectClass cls = ObjectClass::Vehicle;
  double ahead = 20;  // m, its near face ahead of the camera at t = 0
  double speed = 0;   // m/s over the ground, along the ego's heading
  double x0 = 0, x1 = 0, change_at = 1e9, change_for = 1;
};

// Frames at `fps` for `seconds`: the ego from `v0` with acceleration
// `accel(t)` (never below standstill), the cars as the tracker would give
// them (relative position and velocity) while they are from 10 m behind to
// 80 m ahead.
std::vector<FrameObs> synthDrive(double seconds, double fps, double v0, const std::function<double(double)>& accel,
                                 const std::vector<SynthCar>& cars = {}, double t0 = 0) {
  std::vector<FrameObs> out;
  double v = v0, s = 0;
  const double dt = 1.0 / fps;
  for (int i = 0; i * dt <= seconds + 1e-9; i++) {
    const double t = i * dt;
    FrameObs f;
    f.index = i;
    f.t = t0 + t;
    f.speed = v;
    f.accel = v > 0 || accel(t) > 0 ? accel(t) : 0.0;
    f.z = s;
    for (const SynthCar& c : cars) {
      const double u = std::clamp((t - c.change_at) / c.change_for, 0.0, 1.0);
      TrackObs o;
      o.id = c.id;
      o.cls = c.cls;
      o.x = c.x0 + (c.x1 - c.x0) * u;
      o.vx = u > 0 && u < 1 ? (c.x1 - c.x0) / c.change_for : 0.0;
      o.z = c.ahead + c.speed * t - s;
      o.vz = c.speed - v;
      if (o.z > -10 && o.z < 80) f.tracks.push_back(o);
    }
    out.push_back(f);
    s += v * dt;
    v = std::max(0.0, v + accel(t) * dt);
  }
  return out;
}

WorldHistory historyOf(const std::vector<FrameObs>& frames) {
  WorldHistory w;
  for (const FrameObs& f : frames) w.push(f);
  return w;
}

DefinitionFailure check(const std::string& event, double start, double end, const std::vector<FrameObs>& frames,
                        uint64_t actor = 0) {
  Detection d;
  d.event = event;
  d.start = start;
  d.end = end;
  if (actor) d.actors = {actor};
  return checkDefinition(d, historyOf(frames), DefinitionSettings());
}

// Braking at `rate` from `from` s on (to a standstill: the ego never reverses).
std::function<double(double)> braking(double from, double rate) {
  return [=](double t) { return t >= from ? -rate : 0.0; };
}

}  // namespace

TEST(Definitions, SuddenStopNeedsAHardPeakAndAStandstillWithin3s) {
  // 12 m/s braking at 6 m/s² from t = 2: stopped at t = 4.
  const auto stop = synthDrive(8, 10, 12, braking(2, 6));
  EXPECT_EQ(check("sudden-stop-vehicle", 2, 4, stop), DefinitionFailure::Holds);
  EXPECT_EQ(check("sudden-stop-pedestrian", 2, 4, stop), DefinitionFailure::Holds);
  // solidWhiteRight's: steady freeway speed, a 2.85 m/s² dip.
  const auto dip = synthDrive(8, 30, 22, [](double t) { return t > 3 && t < 4 ? -2.85 : 0.0; });
  EXPECT_EQ(check("sudden-stop-vehicle", 3, 4, dip), DefinitionFailure::BrakingTooSoft);
  // Hard, but only from 20 to 8 m/s: no standstill.
  const auto slowdown = synthDrive(8, 10, 20, [](double t) { return t > 2 && t < 4 ? -6.0 : 0.0; });
  EXPECT_EQ(check("sudden-stop", 2, 4, slowdown), DefinitionFailure::NoStandstill);
  // Hard at first, then a slow roll to a stop 6 s after the peak.
  const auto late = synthDrive(12, 10, 14, [](double t) { return t < 2 ? 0.0 : t < 2.5 ? -5.0 : -1.6; });
  EXPECT_EQ(check("sudden-stop", 2, 9.5, late), DefinitionFailure::NoStandstill);
  // One frame's odometry spike at cruising speed is no peak.
  const auto spike = synthDrive(6, 30, 0.4, [](double t) { return std::abs(t - 3) < 0.02 ? -6.0 : 0.0; });
  EXPECT_EQ(check("sudden-stop", 2.9, 3.1, spike), DefinitionFailure::BrakingTooSoft);
}

TEST(Definitions, SuddenStopPeakIsRobustToAccelerationNoise) {
  // The noise model's σ = 0.3 m/s² on a true 5.5 m/s² stop: still a peak.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  auto frames = synthDrive(8, 10, 12, braking(2, 5.5));
  for (FrameObs& f : frames) f.accel += noise(rng);
  EXPECT_EQ(check("sudden-stop-vehicle", 2, 4.2, frames), DefinitionFailure::Holds);
  // And a 3.0 m/s² stop with the same noise is still not one.
  auto soft = synthDrive(8, 10, 8, braking(2, 3.0));
  for (FrameObs& f : soft) f.accel += noise(rng);
  EXPECT_EQ(check("sudden-stop-vehicle", 2, 4.7, soft), DefinitionFailure::BrakingTooSoft);
}

TEST(Definitions, LongStoppingNeeds15sBelow03mps) {
  const auto sixteen = synthDrive(20, 10, 0, [](double) { return 0.0; });
  EXPECT_EQ(check("long-stopping", 2, 18, sixteen), DefinitionFailure::Holds);
  auto fourteen = sixteen;
  for (FrameObs& f : fourteen)
    if (f.t > 16) f.speed = 2.0;  // moving off 14 s after the start of the interval
  EXPECT_EQ(check("long-stopping", 2, 18, fourteen), DefinitionFailure::NotStoppedLongEnough);
}

TEST(Definitions, SuddenAccelerationNeeds03gFor1s) {
  const auto hard = synthDrive(8, 10, 0, [](double t) { return t > 2 && t < 4 ? 3.5 : 0.0; });
  EXPECT_EQ(check("sudden-acceleration", 2, 4, hard), DefinitionFailure::Holds);
  const auto brief = synthDrive(8, 10, 0, [](double t) { return t > 2 && t < 2.6 ? 3.5 : 0.0; });
  EXPECT_EQ(check("sudden-acceleration", 2, 2.6, brief), DefinitionFailure::AccelerationTooShort);
  const auto firm = synthDrive(8, 10, 0, [](double t) { return t > 2 && t < 5 ? 2.5 : 0.0; });
  EXPECT_EQ(check("sudden-acceleration", 2, 5, firm), DefinitionFailure::AccelerationTooShort);
}

TEST(Definitions, PassingAParkedCarIsNoOvertake) {
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 8;
  slow.x0 = slow.x1 = 3.4;  // the next lane
  const auto pass = synthDrive(8, 10, 16, [](double) { return 0.0; }, {slow});
  EXPECT_EQ(check("overtake", 0.5, 6, pass, 1), DefinitionFailure::Holds);
  SynthCar parked = slow;
  parked.speed = 0;
  parked.ahead = 60;
  const auto street = synthDrive(8, 10, 16, [](double) { return 0.0; }, {parked});
  EXPECT_EQ(check("overtake", 2.5, 5, street, 1), DefinitionFailure::NotSameDirection);
  // KITTI 00's parked cars as ppdtrack measures them: the relative speed
  // 35 % short, so they seem to roll at 3.3 m/s beside an ego at 9.2 m/s.
  SynthCar misread = parked;
  misread.speed = 3.3;
  misread.ahead = 15;
  misread.x0 = misread.x1 = -5.5;
  const auto kitti = synthDrive(5, 10, 9.2, [](double) { return 0.0; }, {misread});
  EXPECT_EQ(check("overtake", 0.5, 4, kitti, 1), DefinitionFailure::NotSameDirection);
  SynthCar oncoming = parked;
  oncoming.speed = -12;
  oncoming.ahead = 75;
  const auto road = synthDrive(4, 10, 16, [](double) { return 0.0; }, {oncoming});
  EXPECT_EQ(check("overtake", 1.5, 3, road, 1), DefinitionFailure::NotSameDirection);
  // A car we fall behind is not one we overtake.
  SynthCar fast = slow;
  fast.speed = 20;
  fast.ahead = 6;
  const auto behind = synthDrive(4, 10, 16, [](double) { return 0.0; }, {fast});
  EXPECT_EQ(check("overtake", 0.5, 3, behind, 1), DefinitionFailure::NotPassing);
  EXPECT_EQ(check("overtake", 0.5, 3, pass), DefinitionFailure::NoActor);
}

TEST(Definitions, OvertakenNeedsACarFasterThanTheEgoInItsDirection) {
  SynthCar fast;
  fast.ahead = -8;
  fast.speed = 18;
  fast.x0 = fast.x1 = -3.4;
  const auto passed = synthDrive(6, 10, 11, [](double) { return 0.0; }, {fast});
  EXPECT_EQ(check("overtaken", 0.5, 4, passed, 1), DefinitionFailure::Holds);
  // Parked cars that a tracker's id switch placed behind, then ahead: world speed 0.
  SynthCar parked = fast;
  parked.speed = 0;
  parked.ahead = 40;
  const auto street = synthDrive(3, 10, 11, [](double) { return 0.0; }, {parked});
  EXPECT_EQ(check("overtaken", 0.5, 2.5, street, 1), DefinitionFailure::NotSameDirection);
  // A car 40 m ahead pulling away in the next lane (the protocol's cruise on
  // a bend): never beside us, no pass.
  SynthCar away = fast;
  away.ahead = 40;
  away.speed = 14;
  const auto ahead = synthDrive(6, 10, 11, [](double) { return 0.0; }, {away});
  EXPECT_EQ(check("overtaken", 0.5, 4, ahead, 1), DefinitionFailure::NeverNear);
}

TEST(Definitions, APassIsByACarInALaneBesideOurs) {
  // Overtaken by a car two lanes to the left (a freeway's second lane over):
  // a pass. The same motion 20 m to the side (KITTI 00: a track coasting
  // out of view on the far side of a junction) is in no lane beside ours.
  SynthCar fast;
  fast.ahead = -8;
  fast.speed = 18;
  fast.x0 = fast.x1 = -7.0;
  EXPECT_EQ(check("overtaken", 0.5, 4, synthDrive(6, 10, 11, [](double) { return 0.0; }, {fast}), 1),
            DefinitionFailure::Holds);
  fast.x0 = fast.x1 = -20.0;
  EXPECT_EQ(check("overtaken", 0.5, 4, synthDrive(6, 10, 11, [](double) { return 0.0; }, {fast}), 1),
            DefinitionFailure::NotBeside);
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 8;
  slow.x0 = slow.x1 = 7.0;
  EXPECT_EQ(check("overtake", 0.5, 6, synthDrive(8, 10, 16, [](double) { return 0.0; }, {slow}), 1),
            DefinitionFailure::Holds);
  slow.x0 = slow.x1 = -21.0;
  EXPECT_EQ(check("overtake", 0.5, 6, synthDrive(8, 10, 16, [](double) { return 0.0; }, {slow}), 1),
            DefinitionFailure::NotBeside);
}

TEST(Definitions, TheSimulatorLabelsAPassTwoLanesOverAsTheChecksAcceptIt) {
  // The ground truth and the sub-events' truth agree with the check above:
  // on a freeway a car passing two lanes to the left is an overtaken (and a
  // car it passes there a passed-by-car), three lanes over it is not.
  auto freeway = [](int lanes, int lane) {
    Json j = Json::parse(R"({"version": 1, "name": "far-pass", "duration": 14,
      "road": {"lanes": 4, "oncoming_lanes": 0, "lane_width": 3.5, "segments": [{"straight": 900}]},
      "ego": {"lane": 0, "speed": 26},
      "actors": [{"id": "fast", "kind": "car", "lane": 2, "ahead": -12, "speed": 31}]})");
    j["road"]["lanes"] = Json(double(lanes));
    j["actors"].asArray()[0]["lane"] = Json(double(lane));
    sim::Drive drive({sim::Scenario::fromJson(j, 1)});
    drive.setFps(10);
    NoiseModel quiet;
    quiet.enabled = false;
    return observe(drive, quiet, 1, "far-pass");
  };
  auto passedBy = [](const ObservedClip& c) {
    int frames = 0;
    for (const FrameTruth& t : c.truth)
      for (const auto& [id, row] : t.tracks) frames += row[std::size_t(subEventIndex("passed-by-car"))];
    return frames;
  };
  const ObservedClip two = freeway(3, 2);
  ASSERT_EQ(two.events.size(), 1u);
  EXPECT_EQ(two.events[0].type, "overtaken");
  // From 5 m behind to 15 m ahead at 5 m/s: 4 s of frames.
  EXPECT_NEAR(passedBy(two), 40, 2);
  const ObservedClip three = freeway(4, 3);
  EXPECT_TRUE(three.events.empty());
  EXPECT_EQ(passedBy(three), 0);
}

TEST(Definitions, APassIsJudgedOnTheFramesTheCarWasMeasuredIn) {
  // KITTI 06 through YOLOX, uncalibrated: a car 9.5 m to the left, lost at
  // the frame's side 18 m ahead and coasted for 2.5 s with its last sideways
  // velocity, 2 m/s towards us, "passed" in our neighbour's lane.
  SynthCar far;
  far.ahead = 30;
  far.speed = 7;
  far.x0 = far.x1 = -9.5;
  auto frames = synthDrive(6, 10, 12, [](double) { return 0.0; }, {far});
  for (FrameObs& f : frames)
    for (TrackObs& o : f.tracks)
      if (f.t > 2.0) {
        o.predicted = true;
        o.matched = false;
        o.x = far.x0 + 2.0 * (f.t - 2.0);
        o.vx = 2.0;
      }
  EXPECT_EQ(check("overtake", 3.0, 5.5, frames, 1), DefinitionFailure::NotBeside);
  // The same car measured in the next lane but one, then coasted out of view: a pass.
  for (FrameObs& f : frames)
    for (TrackObs& o : f.tracks) o.x = -6.5;
  EXPECT_EQ(check("overtake", 3.0, 5.5, frames, 1), DefinitionFailure::Holds);
  // KITTI 00 with HOG: a parked car, measured standing, its velocity spoilt
  // to 5.1 m/s our way over its missed frames and coasted at that through
  // the whole interval: no car moving our way.
  SynthCar parked;
  parked.ahead = 25;
  parked.speed = 0;
  parked.x0 = parked.x1 = 3.5;
  auto street = synthDrive(8, 10, 8, [](double) { return 0.0; }, {parked});
  for (FrameObs& f : street)
    for (TrackObs& o : f.tracks)
      if (f.t > 2.0) {
        o.predicted = f.t > 2.6;
        o.matched = false;
        o.vz = 5.1 - f.speed;
      }
  EXPECT_EQ(check("overtake", 3.0, 6.0, street, 1), DefinitionFailure::NotSameDirection);
}

TEST(Definitions, CutInEndsInTheLaneAheadMovingSideways) {
  SynthCar cutter;
  cutter.ahead = 14;
  cutter.speed = 14;
  cutter.x0 = -3.4;
  cutter.x1 = 0;
  cutter.change_at = 2;
  cutter.change_for = 2.4;
  const auto cut = synthDrive(8, 10, 12, [](double) { return 0.0; }, {cutter});
  EXPECT_EQ(check("cut-in", 1.8, 4.6, cut, 1), DefinitionFailure::Holds);
  SynthCar parked = cutter;  // a parked car "cutting in" as the road bends
  parked.speed = 0;
  parked.ahead = 50;
  const auto street = synthDrive(8, 10, 12, [](double) { return 0.0; }, {parked});
  EXPECT_EQ(check("cut-in", 1.8, 3.5, street, 1), DefinitionFailure::NotSameDirection);
  SynthCar far = cutter;  // into our lane, but 45 m ahead
  far.ahead = 45;
  const auto distant = synthDrive(8, 10, 12, [](double) { return 0.0; }, {far});
  EXPECT_EQ(check("cut-in", 1.8, 4.6, distant, 1), DefinitionFailure::NotEndingInLane);
  SynthCar drifting = cutter;  // wanders within the next lane
  drifting.x1 = -2.6;
  const auto wander = synthDrive(8, 10, 12, [](double) { return 0.0; }, {drifting});
  EXPECT_EQ(check("cut-in", 1.8, 4.6, wander, 1), DefinitionFailure::NotEndingInLane);
  SynthCar lead = cutter;  // in our lane all along: the real clips' whole-clip cut-in
  lead.x0 = 0.3;
  lead.x1 = 0;
  lead.speed = 12;
  const auto follow = synthDrive(12, 10, 12, [](double) { return 0.0; }, {lead});
  EXPECT_EQ(check("cut-in", 0.5, 11, follow, 1), DefinitionFailure::NotStartingOutside);
  SynthCar creep = cutter;  // from just outside, at 0.1 m/s
  creep.x0 = -1.9;
  creep.x1 = -1.5;
  creep.change_for = 4;
  const auto slowly = synthDrive(8, 10, 12, [](double) { return 0.0; }, {creep});
  EXPECT_EQ(check("cut-in", 1.8, 6.2, slowly, 1), DefinitionFailure::NoSidewaysMotion);
}

TEST(Definitions, NearCollisionNeedsTimeToCollisionBelow2sFor02s) {
  // 13 m/s braking at 3 m/s² from t = 1 behind a car at 4 m/s: ttc below 2 s
  // from about 1.9 s to 2.5 s.
  auto brakeTo4 = [](double t) { return t >= 1 && t < 4 ? -3.0 : 0.0; };
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 4;
  const auto close = synthDrive(6, 10, 13, brakeTo4, {slow});
  EXPECT_EQ(check("near-collision", 1.5, 3, close, 1), DefinitionFailure::Holds);
  SynthCar further = slow;  // 10 m more room: never below 2 s
  further.ahead = 40;
  const auto room = synthDrive(6, 10, 13, brakeTo4, {further});
  EXPECT_EQ(check("near-collision", 1.5, 3, room, 1), DefinitionFailure::TimeToCollisionTooLong);
  SynthCar beside = slow;  // as close, in the next lane
  beside.x0 = beside.x1 = 3.4;
  const auto next = synthDrive(6, 10, 13, brakeTo4, {beside});
  EXPECT_EQ(check("near-collision", 1.5, 3, next, 1), DefinitionFailure::TimeToCollisionTooLong);
  // Only the tracker's prediction comes that close: not measured.
  auto coasted = close;
  for (FrameObs& f : coasted)
    for (TrackObs& o : f.tracks) o.predicted = f.t > 1.5;
  EXPECT_EQ(check("near-collision", 1.5, 3, coasted, 1), DefinitionFailure::TimeToCollisionTooLong);
  // A far box whose range jumps: 60 m ahead "closing" at 50 m/s, the ego at
  // 6 m/s (KITTI 00).
  SynthCar jumping;
  jumping.ahead = 80;
  jumping.speed = -44;
  const auto jump = synthDrive(1, 10, 6, [](double) { return 0.0; }, {jumping});
  EXPECT_EQ(check("near-collision", 0.3, 0.8, jump, 1), DefinitionFailure::TimeToCollisionTooLong);
  // The same closing speed within the ego's own (a standing car) is one.
  SynthCar standing = jumping;
  standing.ahead = 25;
  standing.speed = 0;
  const auto fast = synthDrive(1, 10, 20, [](double) { return 0.0; }, {standing});
  EXPECT_EQ(check("near-collision", 0.3, 0.8, fast, 1), DefinitionFailure::Holds);
}

TEST(Definitions, OnATurnOnlyWhatIsInThePathEitherWayIsInTheLane) {
  auto none = [](double) { return 0.0; };
  auto turning = [](std::vector<FrameObs> frames, double yaw_rate) {
    for (FrameObs& f : frames) f.yaw_rate = yaw_rate;
    return frames;
  };
  // KITTI 00's right turn at 4 m/s, 0.45 rad/s (a 9 m radius): a parked car
  // 3.8 m right, 8.5 m ahead, closing at 2.8 m/s, lies on the arc but not
  // straight ahead; one 1.3 m left lies straight ahead but 4 m off the arc.
  SynthCar onArc;
  onArc.ahead = 8.5;
  onArc.speed = 4 - 2.8;
  onArc.x0 = onArc.x1 = 3.8;
  EXPECT_EQ(check("near-collision", 0.2, 1.5, turning(synthDrive(2, 10, 4, none, {onArc}), 0.45), 1),
            DefinitionFailure::TimeToCollisionTooLong);
  SynthCar offArc = onArc;
  offArc.x0 = offArc.x1 = -1.3;
  EXPECT_EQ(check("near-collision", 0.2, 1.5, turning(synthDrive(2, 10, 4, none, {offArc}), 0.45), 1),
            DefinitionFailure::TimeToCollisionTooLong);
  // On a straight road the car straight ahead is a near collision...
  SynthCar ahead = onArc;
  ahead.x0 = ahead.x1 = 0.2;
  EXPECT_EQ(check("near-collision", 0.2, 1.5, synthDrive(2, 10, 4, none, {ahead}), 1), DefinitionFailure::Holds);
  // ...and on a freeway bend (25 m/s, 0.02 rad/s) so is a slow car 30 m ahead in our lane.
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 5;
  slow.x0 = slow.x1 = 0.3;
  EXPECT_EQ(check("near-collision", 0.2, 0.8, turning(synthDrive(1.2, 10, 25, none, {slow}), 0.02), 1),
            DefinitionFailure::Holds);
}

namespace {

// Gives every track of `frames` the box a camera of focal length 1000 px,
// 1.5 m up, sees: `w_of(z)` and `h_of(z)` pixels at range z.
std::vector<FrameObs> withBoxes(std::vector<FrameObs> frames, const std::function<double(double)>& w_of,
                                const std::function<double(double)>& h_of) {
  for (FrameObs& f : frames)
    for (TrackObs& o : f.tracks) {
      o.box_w = w_of(o.z);
      o.box_h = h_of(o.z);
    }
  return frames;
}

constexpr double kFocal = 1000, kCameraHeight = 1.5;

}  // namespace

TEST(Definitions, NearCollisionCountsOnlyFramesADetectionWasMatchedIn) {
  // The ttc below 2 s of NearCollisionNeedsTimeToCollisionBelow2sFor02s's
  // first case (1.9-2.5 s), but from 1.5 s on the tracker found no box for
  // the car and went on with its motion model (confirmed, missed > 0; KITTI
  // 00 with its calibration: a HOG box on a painted "30" coasted into 2 s).
  auto brakeTo4 = [](double t) { return t >= 1 && t < 4 ? -3.0 : 0.0; };
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 4;
  auto close = synthDrive(6, 10, 13, brakeTo4, {slow});
  EXPECT_EQ(check("near-collision", 1.5, 3, close, 1), DefinitionFailure::Holds);
  for (FrameObs& f : close)
    for (TrackObs& o : f.tracks) o.matched = f.t <= 1.5;
  EXPECT_EQ(check("near-collision", 1.5, 3, close, 1), DefinitionFailure::TimeToCollisionTooLong);
  // Missed in one frame of three: the other two still make the run.
  for (FrameObs& f : close)
    for (TrackObs& o : f.tracks) o.matched = f.index % 3 != 0;
  EXPECT_EQ(check("near-collision", 1.5, 3, close, 1), DefinitionFailure::Holds);
}

TEST(Definitions, ANearCollisionsActorIsUprightNotFlatOnTheRoad) {
  auto none = [](double) { return 0.0; };
  // A stopped car 30 m ahead, approached at 15 m/s: 1.8 m wide, 1.5 m tall,
  // its box growing with 1/range. A near collision.
  SynthCar stopped;
  stopped.ahead = 30;
  const auto drive = synthDrive(1.8, 10, 15, none, {stopped});
  const auto car = withBoxes(
      drive, [](double z) { return kFocal * 1.8 / z; }, [](double z) { return kFocal * 1.5 / z; });
  EXPECT_EQ(check("near-collision", 0.8, 1.6, car, 1), DefinitionFailure::Holds);
  // The same range and closing speed, a painted marking 1.8 m across and
  // 2 m along the road: its image height is foreshortened, f h L / z², and
  // grows twice as fast as its width.
  const auto marking = withBoxes(
      drive, [](double z) { return kFocal * 1.8 / z; },
      [](double z) { return kFocal * kCameraHeight * 2.0 / (z * (z + 2.0)); });
  EXPECT_EQ(check("near-collision", 0.8, 1.6, marking, 1), DefinitionFailure::NotUpright);
  // A fixed-aspect window (HOG) fitted to the marking's height: its width
  // outgrows 1/range as well.
  const auto window = withBoxes(
      drive, [](double z) { return kFocal * kCameraHeight * 2.0 / (z * (z + 2.0)) / 0.936; },
      [](double z) { return kFocal * kCameraHeight * 2.0 / (z * (z + 2.0)); });
  EXPECT_EQ(check("near-collision", 0.8, 1.6, window, 1), DefinitionFailure::NotUpright);
  // A box that keeps its size while its range halves (KITTI 00 without a
  // calibration: a HOG window on a shadow edge, 139 px for 0.3 s as its
  // track "closed" at 5.5 m/s).
  const auto patch = withBoxes(drive, [](double) { return 139.0; }, [](double) { return 130.0; });
  EXPECT_EQ(check("near-collision", 0.8, 1.6, patch, 1), DefinitionFailure::NotUpright);
  // The car near enough for the frame's bottom to cut its box (a 720-row
  // frame whose horizon is row 360): the height stops growing. Still upright.
  const auto cut = withBoxes(
      drive, [](double z) { return kFocal * 1.8 / z; },
      [](double z) { return std::min(kFocal * 1.5 / z, 360.0 + kFocal * (1.5 - kCameraHeight) / z); });
  EXPECT_EQ(check("near-collision", 0.8, 1.6, cut, 1), DefinitionFailure::Holds);
  // Without boxes (the noise model's tracks) there is nothing to judge.
  EXPECT_EQ(check("near-collision", 0.8, 1.6, drive, 1), DefinitionFailure::Holds);
}

TEST(Definitions, AnOvertakenCarMayComeIntoViewBeyond15m) {
  auto none = [](double) { return 0.0; };
  // A car two lanes over (7 m left) overtaking at 27 m/s against our 24:
  // the camera's view reaches its lane only `from` metres ahead, so the
  // tracker first has it there and follows it on to 30 m.
  auto passing = [&](double from) {
    SynthCar fast;
    fast.ahead = 5;
    fast.speed = 27;
    fast.x0 = fast.x1 = -7.0;
    auto frames = synthDrive(8, 10, 24, none, {fast});
    for (FrameObs& f : frames)
      f.tracks.erase(std::remove_if(f.tracks.begin(), f.tracks.end(),
                                    [&](const TrackObs& o) { return o.z < from || o.z > 30; }),
                     f.tracks.end());
    return frames;
  };
  // Seen from 12 m: within 15 m, as before.
  EXPECT_EQ(check("overtaken", 1, 4, passing(12), 1), DefinitionFailure::Holds);
  // First boxed at 16-20 m (solidWhiteRight's grey sedan: 15.5 m by the
  // track where the labels put it near 10 m): it comes into view during the
  // pass, a pass.
  for (double from : {16.0, 18.0, 19.5}) {
    SCOPED_TRACE(from);
    const double t_in = (from - 5) / 3.0;  // when it reaches `from`
    EXPECT_EQ(check("overtaken", t_in - 0.3, t_in + 2, passing(from), 1), DefinitionFailure::Holds);
  }
  // First seen at 22 m: beyond what a lane beside ours explains.
  EXPECT_EQ(check("overtaken", 5.5, 7.5, passing(22), 1), DefinitionFailure::NeverNear);
  // Seen at 17 m, but long before the detected interval: a car ahead pulling
  // away (the chain drives' false overtakens), not one entering the view.
  EXPECT_EQ(check("overtaken", 5.5, 7.5, passing(17), 1), DefinitionFailure::NeverNear);
}

TEST(Definitions, TailgatingNeedsHeadwayBelow1sFor3sAbove5mps) {
  SynthCar lead;
  lead.ahead = 10;  // bumper gap 8 m at 13 m/s: 0.6 s
  lead.speed = 13;
  const auto close = synthDrive(8, 10, 13, [](double) { return 0.0; }, {lead});
  EXPECT_EQ(check("tailgating", 1, 6, close, 1), DefinitionFailure::Holds);
  // 1.4 s, 2.4 s with the margins: too short.
  EXPECT_EQ(check("tailgating", 1, 2.4, close, 1), DefinitionFailure::HeadwayTooLong);
  SynthCar further = lead;  // bumper gap 14 m: 1.08 s
  further.ahead = 16;
  const auto room = synthDrive(8, 10, 13, [](double) { return 0.0; }, {further});
  EXPECT_EQ(check("tailgating", 1, 6, room, 1), DefinitionFailure::HeadwayTooLong);
  SynthCar slowLead = lead;  // as close in time, at 4 m/s
  slowLead.ahead = 4.4;
  slowLead.speed = 4;
  const auto crawl = synthDrive(8, 10, 4, [](double) { return 0.0; }, {slowLead});
  EXPECT_EQ(check("tailgating", 1, 6, crawl, 1), DefinitionFailure::HeadwayTooLong);
}

TEST(Definitions, IntervalsAreClampedToTheFramesSeenAndNeverEmpty) {
  const auto frames = synthDrive(10, 10, 0, [](double) { return 0.0; }, {}, 5.0);  // frames 5 s to 15 s
  const WorldHistory w = historyOf(frames);
  Detection d;
  d.event = "some-taught-event";
  d.start = 3;
  d.end = 17;
  EXPECT_EQ(checkDefinition(d, w), DefinitionFailure::Holds);
  EXPECT_DOUBLE_EQ(d.start, 5.0);
  EXPECT_DOUBLE_EQ(d.end, 15.0);
  d.start = d.end = 8;
  EXPECT_EQ(checkDefinition(d, w), DefinitionFailure::ZeroLength);
  d.start = 15;
  d.end = 16;  // starts at the last frame: nothing left once clamped
  EXPECT_EQ(checkDefinition(d, w), DefinitionFailure::ZeroLength);
  d.start = 16;
  d.end = 18;
  EXPECT_EQ(checkDefinition(d, w), DefinitionFailure::OutsideTheStream);
  EXPECT_EQ(checkDefinition(d, WorldHistory()), DefinitionFailure::OutsideTheStream);
}

// The online recogniser applies the checks: the bundled sub-event
// classifiers, and trees that say yes to every candidate, so that only the
// checks decide.
namespace {

Model alwaysYes(const std::vector<std::pair<std::string, std::string>>& event_anchor, double end_offset = 0) {
  Model m = Model::load(test::sourceRoot() + "/models/events-default.json");
  m.events.clear();
  for (const auto& [event, anchor] : event_anchor) {
    EventModel e;
    e.name = event;
    e.anchor = subEventIndex(anchor);
    e.end_offset = end_offset;
    Example yes;
    yes.anchor.type = e.anchor;
    yes.positive = true;
    e.tree = StrTree::batch({yes}, m.tree);
    m.events.push_back(std::move(e));
  }
  return m;
}

std::vector<Detection> recognise(const Model& m, const std::vector<FrameObs>& frames, bool checks,
                                 std::vector<Rejection>* rejected = nullptr) {
  RecogniserOptions opt;
  opt.check_definitions = checks;
  Recogniser r(m, opt);
  std::vector<Detection> out;
  for (const FrameObs& f : frames)
    for (Detection& d : r.push(f)) out.push_back(d);
  for (Detection& d : r.finish()) out.push_back(d);
  if (rejected) *rejected = r.takeRejections();
  return latestReports(out);
}

}  // namespace

TEST(Definitions, TheRecogniserReportsOnlyStopsThatAreStops) {
  const Model m = alwaysYes({{"sudden-stop-vehicle", "decelerating"}});
  const auto stop = synthDrive(10, 10, 12, braking(3, 6));
  const auto found = recognise(m, stop, true);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].event, "sudden-stop-vehicle");
  // The freeway dip: the trees (here: anything) say yes, the definition no.
  const auto dip = synthDrive(10, 10, 22, [](double t) { return t > 3 && t < 5 ? -2.85 : 0.0; });
  EXPECT_FALSE(recognise(m, dip, false).empty());
  std::vector<Rejection> why;
  EXPECT_TRUE(recognise(m, dip, true, &why).empty());
  ASSERT_FALSE(why.empty());
  EXPECT_EQ(why[0].why, DefinitionFailure::BrakingTooSoft);
}

TEST(Definitions, TheRecogniserDropsTheOvertakeOfAParkedCar) {
  const Model m = alwaysYes({{"overtake", "passing-car"}});
  SynthCar slow;
  slow.ahead = 30;
  slow.speed = 8;
  slow.x0 = slow.x1 = 3.4;
  const auto pass = synthDrive(10, 10, 16, [](double) { return 0.0; }, {slow});
  const auto found = recognise(m, pass, true);
  ASSERT_FALSE(found.empty());
  EXPECT_EQ(found[0].actors.front(), 1u);
  SynthCar parked = slow;
  parked.speed = 0;
  parked.ahead = 70;
  const auto street = synthDrive(10, 10, 16, [](double) { return 0.0; }, {parked});
  EXPECT_FALSE(recognise(m, street, false).empty());
  std::vector<Rejection> why;
  EXPECT_TRUE(recognise(m, street, true, &why).empty());
  ASSERT_FALSE(why.empty());
  EXPECT_EQ(why[0].why, DefinitionFailure::NotSameDirection);
}

TEST(Definitions, TheRecogniserEndsNoEventAfterTheLastFrameAndNoneIsEmpty) {
  // Learned offsets that push the end 3 s past the anchor: at the end of the
  // stream that is past the last frame.
  const auto stop = synthDrive(5, 10, 12, braking(3, 6));
  const auto found = recognise(alwaysYes({{"sudden-stop-vehicle", "decelerating"}}, 3.0), stop, true);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LE(found[0].end, stop.back().t);
  EXPECT_GT(found[0].end, found[0].start);
  EXPECT_GT(recognise(alwaysYes({{"sudden-stop-vehicle", "decelerating"}}, 3.0), stop, false)[0].end, stop.back().t);
  // Offsets that collapse the interval to a point (as the real clips' 0 s overtakes).
  const Model point = alwaysYes({{"sudden-stop-vehicle", "decelerating"}}, -30.0);
  const auto collapsed = recognise(point, stop, false);
  ASSERT_FALSE(collapsed.empty());
  EXPECT_DOUBLE_EQ(collapsed[0].start, collapsed[0].end);
  std::vector<Rejection> why;
  EXPECT_TRUE(recognise(point, stop, true, &why).empty());
  ASSERT_FALSE(why.empty());
  EXPECT_TRUE(why[0].why == DefinitionFailure::ZeroLength || why[0].why == DefinitionFailure::OutsideTheStream);
}
