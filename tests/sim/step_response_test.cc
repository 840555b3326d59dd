// The SO-101 follower's gain presets, step by step: a 0.5 rad step of one joint's target from rest, contact off
// (so the table cannot shape the response), gravity on. Rise time (10 % -> 90 %), overshoot, 2 % settling time and
// peak speed are measured here and documented in scenes/README.md; each must stay within its band of the
// documented figure.
//
// Protocol: every joint starts at 0 with its target at 0 and settles for 0.5 s; then one joint's target steps by
// +0.5 rad and the response is recorded for 2 s at the physics step (2 ms).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/mujoco/actuators.h"
#include "sim/mujoco/model.h"
#include "tests/sim/sim_test_util.h"

namespace tb::sim {
namespace {

using testing::Repo;

constexpr double kStepRad = 0.5;
constexpr double kSettleBeforeS = 0.5;
constexpr double kRecordS = 2.0;
constexpr double kSettleBand = 0.02;  // of the step: 10 mrad

struct StepResponse {
  double rise_s = NAN;       // 10 % -> 90 % of the step
  double overshoot = NAN;    // fraction of the step beyond it
  double settle_s = NAN;     // last time outside +-2 % of the step, from the step
  double peak_speed = NAN;   // rad/s
};

// The scene with <option><flag contact="disable"/></option>: nothing collides, the servo alone shapes the step.
Model LoadWithoutContacts(const std::string& preset) {
  std::ifstream in(Repo(testing::kSo101Scene));
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string option = "<option timestep=\"0.002\" integrator=\"Euler\"/>";
  const std::size_t at = xml.find(option);
  EXPECT_NE(at, std::string::npos) << "the scene's <option> changed; update this test";
  xml.replace(at, option.size(),
              "<option timestep=\"0.002\" integrator=\"Euler\"><flag contact=\"disable\"/></option>");
  return Model::FromString(xml, "so101_follower_no_contact.xml", {.gain_preset = preset});
}

StepResponse MeasureStep(const std::string& preset, const std::string& joint) {
  const Model model = LoadWithoutContacts(preset);
  Data data(model);
  const ActuatorMap actuators(model);
  const JointActuator& actuator = actuators.Get(joint);
  const auto q = [&] { return data.qpos(actuator.qpos_address); };
  const auto qdot = [&] { return data.qvel(actuator.dof_address); };
  const int settle_steps = static_cast<int>(std::lround(kSettleBeforeS / model.timestep()));
  const int record_steps = static_cast<int>(std::lround(kRecordS / model.timestep()));
  for (int s = 0; s < settle_steps; ++s) Step(model, data);
  const double start = q();
  data.ctrl(actuator.actuator_id) += kStepRad;
  const double target = start + kStepRad;
  StepResponse response;
  double t10 = NAN, t90 = NAN, peak = start, peak_speed = 0.0, last_outside = 0.0;
  for (int s = 1; s <= record_steps; ++s) {
    Step(model, data);
    const double t = s * model.timestep();
    const double progress = (q() - start) / kStepRad;
    if (std::isnan(t10) && progress >= 0.1) t10 = t;
    if (std::isnan(t90) && progress >= 0.9) t90 = t;
    peak = std::max(peak, q());
    peak_speed = std::max(peak_speed, std::abs(qdot()));
    if (std::abs(q() - target) > kSettleBand * kStepRad) last_outside = t;
  }
  response.rise_s = t90 - t10;
  response.overshoot = std::max(0.0, (peak - target) / kStepRad);
  response.settle_s = last_outside;
  response.peak_speed = peak_speed;
  return response;
}

// The documented figures (scenes/README.md) and the band each measurement must stay in: the step response is a
// deterministic simulation, so the bands only leave room for another compiler or libm.
struct Documented {
  const char* preset;
  const char* joint;
  StepResponse figures;
};
constexpr double kTimeTolS = 0.004;     // two physics steps
constexpr double kOvershootTol = 0.01;  // one point of the step
constexpr double kSpeedTol = 0.03;      // fraction of the documented peak speed

const Documented kDocumented[] = {
    {"kp998_kv", "shoulder_pan", {0.104, 0.167, 0.328, 4.81}},
    {"kp998_kv", "elbow_flex", {0.092, 0.187, 0.270, 5.48}},
    {"menagerie", "shoulder_pan", {0.116, 0.154, 0.344, 4.32}},
    {"menagerie", "elbow_flex", {0.100, 0.181, 0.286, 4.98}},
    {"kp998", "shoulder_pan", {0.404, 0.009, 0.506, 0.99}},
    {"kp998", "elbow_flex", {0.356, 0.009, 0.446, 1.13}},
    {"kp17.8", "shoulder_pan", {0.108, 0.216, 0.472, 4.40}},
    {"kp17.8", "elbow_flex", {0.094, 0.185, 0.452, 4.90}},
};

void PrintTo(const Documented& documented, std::ostream* out) { *out << documented.preset << " " << documented.joint; }

class StepResponseTest : public testing::SimTest, public ::testing::WithParamInterface<Documented> {};

TEST_P(StepResponseTest, MatchesTheDocumentedFigures) {
  const Documented& documented = GetParam();
  const StepResponse measured = MeasureStep(documented.preset, documented.joint);
  // One line per case, in the README table's order, so the table can be regenerated from a test run.
  std::printf("step response | %s | %s | %.3f s | %.1f %% | %.3f s | %.2f rad/s\n", documented.preset,
              documented.joint, measured.rise_s, 100.0 * measured.overshoot, measured.settle_s, measured.peak_speed);
  EXPECT_NEAR(measured.rise_s, documented.figures.rise_s, kTimeTolS);
  EXPECT_NEAR(measured.overshoot, documented.figures.overshoot, kOvershootTol);
  EXPECT_NEAR(measured.settle_s, documented.figures.settle_s, kTimeTolS);
  EXPECT_NEAR(measured.peak_speed, documented.figures.peak_speed, kSpeedTol * documented.figures.peak_speed);
}

INSTANTIATE_TEST_SUITE_P(Presets, StepResponseTest, ::testing::ValuesIn(kDocumented),
                         [](const ::testing::TestParamInfo<Documented>& param) {
                           std::string name = std::string(param.param.preset) + "_" + param.param.joint;
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

// kv inside the force-limited actuator is what makes the faithful servo fast: the folded-damping preset with the
// same kp and force limit is speed-capped near 3.35 / 3.331 = 1 rad/s (measured 0.99 against 4.81 rad/s, the
// STS3215's datasheet no-load speed being about 4.7 rad/s).
using PresetSpeedTest = testing::SimTest;

TEST_F(PresetSpeedTest, KvInsideTheActuatorIsFourTimesFasterThanFolded) {
  const StepResponse with_kv = MeasureStep("kp998_kv", "shoulder_pan");
  const StepResponse folded = MeasureStep("kp998", "shoulder_pan");
  EXPECT_GT(with_kv.peak_speed, 4.0 * folded.peak_speed);
  EXPECT_LT(folded.peak_speed, 1.1);
}

}  // namespace
}  // namespace tb::sim
