// The analysis elements' one clock (ppd/frame_clock.hpp): running time,
// untimed frames from the caps' frame step then from the last step, steps
// back, gaps, and a reset.
#include "ppd/frame_clock.hpp"

#include <gtest/gtest.h>

using ppd::FrameClock;
using ppd::FrameTime;

namespace {
constexpr int64_t kMs = 1000000;
}

TEST(FrameClock, TimedFramesAreTheirRunningTimeAndStepsAreExact) {
  FrameClock c;
  const FrameTime a = c.push(1000 * kMs);
  EXPECT_TRUE(a.first);
  EXPECT_DOUBLE_EQ(a.t, 1.0);
  EXPECT_DOUBLE_EQ(a.dt, FrameClock::kDefaultStep) << "the first frame: one frame step";
  const FrameTime b = c.push(1033 * kMs + 333333);
  EXPECT_FALSE(b.first || b.untimed || b.backwards || b.behind || b.gap);
  EXPECT_EQ(b.dt, double(33 * kMs + 333333) / 1e9) << "from the nanoseconds, not from two doubles";
  EXPECT_DOUBLE_EQ(b.before, 1.0);
  EXPECT_EQ(c.frames(), 2u);
}

TEST(FrameClock, UntimedFramesTakeTheCapsStepThenTheLastStepThenAThirtieth) {
  FrameClock none;
  EXPECT_DOUBLE_EQ(none.push(std::nullopt).t, 0.0) << "nothing before: at 0";
  EXPECT_NEAR(none.push(std::nullopt).t, 1.0 / 30, 1e-9);

  FrameClock measured;
  measured.push(0);
  measured.push(100 * kMs);
  const FrameTime u = measured.push(std::nullopt);
  EXPECT_TRUE(u.untimed);
  EXPECT_NEAR(u.t, 0.2, 1e-9) << "the last measured step";
  EXPECT_NEAR(u.dt, 0.1, 1e-9);

  FrameClock caps;
  caps.setFrameStep(0.04);
  caps.push(0);
  caps.push(100 * kMs);
  EXPECT_NEAR(caps.push(std::nullopt).t, 0.14, 1e-9) << "the caps' frame rate comes first";
  EXPECT_NEAR(caps.push(200 * kMs).dt, 0.06, 1e-9) << "the next timed frame steps from the untimed one";
}

TEST(FrameClock, StepsOfASecondOrMoreAreNotTakenForTheFrameStep) {
  FrameClock c;
  c.push(0);
  c.push(50 * kMs);
  c.push(3000 * kMs);  // a pause, not the frame rate
  EXPECT_NEAR(c.push(std::nullopt).t, 3.05, 1e-9);
}

TEST(FrameClock, AStepBackRestartsTheClockThereAndIsOneFrameStep) {
  FrameClock c;
  c.setFrameStep(0.1);
  for (int i = 0; i < 10; i++) c.push(i * 100 * kMs);
  const FrameTime back = c.push(500 * kMs);
  EXPECT_TRUE(back.backwards);
  EXPECT_TRUE(back.behind);
  EXPECT_FALSE(back.gap);
  EXPECT_DOUBLE_EQ(back.t, 0.5);
  EXPECT_DOUBLE_EQ(back.before, 0.9);
  EXPECT_DOUBLE_EQ(back.dt, 0.1);
  const FrameTime next = c.push(600 * kMs);
  EXPECT_FALSE(next.backwards) << "measured from the restarted time";
  EXPECT_TRUE(next.behind) << "still before the latest time";
  EXPECT_NEAR(next.dt, 0.1, 1e-12);
  const FrameTime same = c.push(600 * kMs);
  EXPECT_FALSE(same.backwards) << "standing still is not going back";
  EXPECT_DOUBLE_EQ(same.dt, 0.1) << "but it is one frame step";
  for (int i = 7; i <= 9; i++) c.push(i * 100 * kMs);
  EXPECT_FALSE(c.push(1000 * kMs).behind) << "past the latest time again";
}

TEST(FrameClock, GapsByTimeOrMarkedButNotAtTheFirstFrame) {
  FrameClock c;
  c.setMaxGap(2.0);
  c.markGap();
  EXPECT_FALSE(c.push(0).gap) << "nothing before the first frame to span";
  EXPECT_FALSE(c.push(2000 * kMs).gap) << "exactly the longest gap is not across one";
  const FrameTime far = c.push(4001 * kMs);
  EXPECT_TRUE(far.gap);
  EXPECT_NEAR(far.dt, 2.001, 1e-12);
  c.markGap();
  EXPECT_TRUE(c.push(4034 * kMs).gap) << "a ppd-gap";
  EXPECT_FALSE(c.push(4067 * kMs).gap) << "once";
  FrameClock never;
  never.push(0);
  EXPECT_FALSE(never.push(3600000 * kMs).gap) << "no longest gap: none by time";
}

TEST(FrameClock, AResetForgetsTheFramesButKeepsTheCapsStep) {
  FrameClock c;
  c.setFrameStep(0.05);
  c.push(10000 * kMs);
  c.push(10100 * kMs);
  c.reset();
  EXPECT_EQ(c.frames(), 0u);
  const FrameTime f = c.push(2000 * kMs);
  EXPECT_TRUE(f.first);
  EXPECT_FALSE(f.backwards || f.behind) << "a flush is no step back";
  EXPECT_DOUBLE_EQ(f.dt, 0.05);
  EXPECT_DOUBLE_EQ(c.step(), 0.05);
}
