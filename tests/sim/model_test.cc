// sim::Model / sim::Data: loading MJCF and URDF, load errors, gain presets, warnings read-out.

#include "sim/mujoco/model.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "retarget/core/error.h"
#include "tests/sim/sim_test_util.h"

namespace tb::sim {
namespace {

using ::testing::HasSubstr;
using testing::Repo;
using testing::SimTest;

using ModelTest = SimTest;

TEST_F(ModelTest, RunsOnMujoco222) { EXPECT_EQ(MujocoVersion(), 222); }

TEST_F(ModelTest, LoadErrorNamesTheFileAndMujocosMessage) {
  const std::string path = ::testing::TempDir() + "tb_sim_bad_model.xml";
  {
    std::FILE* file = std::fopen(path.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fputs("<mujoco><worldbody><geom type=\"box\" size=\"0.1 0.1 0.1\" kv=\"1\"/></worldbody></mujoco>", file);
    std::fclose(file);
  }
  try {
    (void)Model::FromFile(path);
    FAIL() << "expected a load error";
  } catch (const tb::Error& error) {
    EXPECT_THAT(error.what(), HasSubstr(path));
    EXPECT_THAT(error.what(), HasSubstr("unrecognized attribute: 'kv'"));
  }
}

TEST_F(ModelTest, MissingFileIsAnError) {
  EXPECT_THAT([] { (void)Model::FromFile("/nonexistent/scene.xml"); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("/nonexistent/scene.xml")));
}

TEST_F(ModelTest, LoadsFromStringAndNamesTheSourceOnError) {
  const Model model = Model::FromString(
      R"(<mujoco><worldbody><body><joint name="hinge"/><geom size="0.1" mass="1"/></body></worldbody></mujoco>)",
      "inline.xml");
  EXPECT_EQ(model.nq(), 1);
  EXPECT_TRUE(model.load_warning().empty());
  EXPECT_THAT([] { (void)Model::FromString("<mujoco><worldbody><bogus/></worldbody></mujoco>", "broken.xml"); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("broken.xml")));
  // MuJoCo's message spans lines, the line number on the last: it arrives as one line, line number included.
  try {
    (void)Model::FromString("<mujoco>\n<worldbody>\n<bogus/></worldbody></mujoco>", "broken.xml");
    FAIL() << "a schema violation loaded";
  } catch (const tb::Error& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_THAT(message, HasSubstr("unrecognized element; Element 'bogus', line 3"));
  }
  EXPECT_THAT([] { (void)Model::FromFile("/dev/zero"); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("cannot read scene '/dev/zero': not a regular file")));
}

TEST_F(ModelTest, AGainPresetWithANonFiniteValueIsRefusedByName) {
  constexpr const char* kScene = R"(<mujoco><custom><numeric name="gain_preset:broken" data="100 nan 0.1 0 0"/></custom>
    <worldbody><body><joint name="j"/><geom size="0.1" mass="1"/></body></worldbody>
    <actuator><position joint="j" kp="10"/></actuator></mujoco>)";
  EXPECT_THAT([&] { (void)Model::FromString(kScene, "preset.xml", {.gain_preset = "broken"}); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("gain preset 'broken' in 'preset.xml': force limit is nan; "
                                                            "expected a finite value >= 0")));
  // MuJoCo's compiler warns about the NaN it was given on purpose: do not let the fixture fail on it.
  SetUp();
}

TEST_F(ModelTest, LoadsUrdf) {
  const Model model = Model::FromFile(Repo("scenes/so101_leader.urdf"));
  EXPECT_EQ(model.nq(), 6);
  EXPECT_TRUE(model.FindId("joint", "wrist_roll").has_value());
}

TEST_F(ModelTest, GainPresetsRewriteActuatorsAndJoints) {
  const Model stiff = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998"});
  const Model soft = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp17.8"});
  EXPECT_EQ(stiff.gain_preset(), "kp998");
  EXPECT_THAT(soft.GainPresetNames(), ::testing::ElementsAre("kp998_kv", "menagerie", "kp998", "kp17.8"));
  // kp998_kv puts kv inside the force-limited actuator (bias -kv * velocity) and keeps the passive damping at 0.6.
  const Model with_kv = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv"});
  const mjModel* m = with_kv.raw();
  for (int a = 0; a < m->nu; ++a) {
    EXPECT_DOUBLE_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -2.731) << "actuator " << a;
    EXPECT_DOUBLE_EQ(m->dof_damping[m->jnt_dofadr[m->actuator_trnid[2 * a]]], 0.6) << "actuator " << a;
  }
  EXPECT_DOUBLE_EQ(stiff.raw()->actuator_biasprm[2], 0.0);
  // The details are checked through the scene tests (raw MuJoCo fields); here: an unknown preset lists the known.
  EXPECT_THAT([] { (void)Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp9000"}); },
              ::testing::ThrowsMessage<tb::Error>(
                  ::testing::AllOf(HasSubstr("kp9000"), HasSubstr("kp998"), HasSubstr("kp17.8"))));
}

// LoadOptions::gain_preset_if_declared (`teleopbench run`'s default preset): applied where the file declares it,
// skipped where it does not; without it, a preset the file lacks is an error naming the file and its presets.
TEST_F(ModelTest, APresetIfDeclaredAppliesOnlyWhereTheFileDeclaresIt) {
  const LoadOptions if_declared{.gain_preset = "kp998_kv", .gain_preset_if_declared = true};
  EXPECT_EQ(Model::FromFile(Repo(testing::kSo101Scene), if_declared).gain_preset(), "kp998_kv");
  const Model panda = Model::FromFile(Repo(testing::kPandaScene), if_declared);
  EXPECT_EQ(panda.gain_preset(), "");
  const Model own = Model::FromFile(Repo(testing::kPandaScene));
  for (int a = 0; a < own.nu(); ++a) {
    EXPECT_EQ(panda.raw()->actuator_gainprm[a * mjNGAIN], own.raw()->actuator_gainprm[a * mjNGAIN]) << "actuator " << a;
  }
  EXPECT_THAT([] { (void)Model::FromFile(Repo(testing::kPandaScene), {.gain_preset = "kp998_kv"}); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr(
                  "panda_follower.xml' declares no gain preset 'kp998_kv'; it declares none (it runs on its own "
                  "gains without a preset)")));
}

// LoadOptions::kp overrides the preset's stiffness only: its kv and force limit stay.
TEST_F(ModelTest, AKpOverrideChangesTheStiffnessOnly) {
  const Model tuned = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv", .kp = 12.5});
  const Model preset = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv"});
  const mjModel* m = tuned.raw();
  for (int a = 0; a < m->nu; ++a) {
    EXPECT_EQ(m->actuator_gainprm[a * mjNGAIN], 12.5) << "actuator " << a;
    EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 1], -12.5) << "actuator " << a;
    EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 2], preset.raw()->actuator_biasprm[a * mjNBIAS + 2]);
    EXPECT_EQ(m->actuator_forcerange[2 * a + 1], preset.raw()->actuator_forcerange[2 * a + 1]);
  }
  EXPECT_THAT([] { (void)Model::FromFile(Repo(testing::kSo101Scene), {.kp = -1.0}); },
              ::testing::ThrowsMessage<tb::Error>(HasSubstr("kp must be > 0 and finite, got -1")));
}

TEST_F(ModelTest, FindIdRejectsUnknownTypes) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  EXPECT_TRUE(model.FindId("site", "ee").has_value());
  EXPECT_FALSE(model.FindId("site", "nope").has_value());
  EXPECT_THROW((void)model.FindId("tendon", "x"), tb::Error);
}

TEST_F(ModelTest, TakeWarningsReadsAndClearsMujocosCounters) {
  const Model model = Model::FromString(
      R"(<mujoco><worldbody><body><joint name="hinge"/><geom size="0.1" mass="1"/></body></worldbody></mujoco>)",
      "nan.xml");
  Data data(model);
  Step(model, data);
  EXPECT_FALSE(TakeWarnings(data).any());
  // A NaN position makes MuJoCo raise badqpos (and reset the state); the handler counts the message.
  const std::int64_t before = GlobalWarningCount();
  data.qpos()[0] = std::nan("");
  Step(model, data);
  const StepWarnings warnings = TakeWarnings(data);
  EXPECT_EQ(warnings.counts[4], 1) << warnings.ToString();
  EXPECT_EQ(warnings.ToString(), "badqpos x1");
  EXPECT_FALSE(TakeWarnings(data).any());
  EXPECT_EQ(GlobalWarningCount(), before + 1);
  EXPECT_THAT(LastWarningMessage(), HasSubstr("QPOS"));
  // This test provoked its warning on purpose: do not let the fixture fail on it.
  SetUp();
}

TEST_F(ModelTest, ResetToKeyframe) {
  const Model model = Model::FromFile(Repo(testing::kPandaScene));
  Data data(model);
  Reset(model, data, "home");
  EXPECT_NEAR(data.qpos()[7 + 3], -2.356194, 1e-12);  // the cube's free joint comes first
  EXPECT_NEAR(data.ctrl()[3], -2.356194, 1e-12);
  EXPECT_THAT([&] { Reset(model, data, "away"); }, ::testing::ThrowsMessage<tb::Error>(HasSubstr("home")));
}

}  // namespace
}  // namespace tb::sim
