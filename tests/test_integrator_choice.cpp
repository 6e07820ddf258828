// -ts_type auto (include/sphark/integrator_choice.hpp): the spread of the stable steps and the
// rule that picks single rate or kdkbins from it.
#include <gtest/gtest.h>

#include <vector>

#include "sphark/integrator_choice.hpp"

using namespace sphark;

// Steps h / v_sig of 1/1, 2/1 and 4/0.5 = 8: spread 8; work ratio 3 / (1 (1/1 + 1/2 + 1/8)).
TEST(IntegratorChoice, SpreadAndWorkRatioOfTheStableSteps) {
  const std::vector<double> h = {1, 2, 4}, v = {1, 1, 0.5};
  const StepSpread s = StableStepSpread(h.data(), v.data(), 3);
  EXPECT_EQ(s.counted, 3);
  EXPECT_DOUBLE_EQ(s.min_dt, 1);
  EXPECT_DOUBLE_EQ(s.max_dt, 8);
  EXPECT_DOUBLE_EQ(s.spread, 8);
  EXPECT_DOUBLE_EQ(s.work_ratio, 3 / (1 + 0.5 + 0.125));
}

// A particle without signal (v_sig = 0: any step is stable) is left out; none left: spread 1.
TEST(IntegratorChoice, ParticlesWithoutSignalAreLeftOut) {
  const std::vector<double> h = {1, 1, 1}, v = {2, 0, 1};
  const StepSpread s = StableStepSpread(h.data(), v.data(), 3);
  EXPECT_EQ(s.counted, 2);
  EXPECT_DOUBLE_EQ(s.spread, 2);
  const std::vector<double> none = {0, 0, 0};
  const StepSpread z = StableStepSpread(h.data(), none.data(), 3);
  EXPECT_EQ(z.counted, 0);
  EXPECT_DOUBLE_EQ(z.spread, 1);
  EXPECT_DOUBLE_EQ(z.work_ratio, 1);
}

// Multirate only above the threshold, and never where kdkbins cannot take the run.
TEST(IntegratorChoice, MultirateAboveTheThresholdWhereKdkbinsCanRun) {
  StepSpread s;
  s.spread = 4;
  IntegratorChoice c = ChooseIntegrator(s, 4, "", "cvode");
  EXPECT_FALSE(c.multirate);
  EXPECT_EQ(c.type, "cvode");
  EXPECT_NE(c.reason.find("<= 4"), std::string::npos) << c.reason;
  s.spread = 4.5;
  c = ChooseIntegrator(s, 4, "", "cvode");
  EXPECT_TRUE(c.multirate);
  EXPECT_EQ(c.type, "kdkbins");
  EXPECT_NE(c.reason.find("> 4"), std::string::npos) << c.reason;
  s.spread = 1e4;
  c = ChooseIntegrator(s, 4, "implicit physics is on", "arkode");
  EXPECT_FALSE(c.multirate);
  EXPECT_EQ(c.type, "arkode");
  EXPECT_EQ(c.reason.find("implicit physics is on"), 0u) << c.reason;
}
