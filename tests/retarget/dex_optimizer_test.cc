// dex-retargeting's optimisers, SeqRetargeting and the low-pass filter (retarget/dexhand/optimizer.h,
// seq_retargeting.h) on the shipped LEAP Hand. The golden objective and gradient values are upstream's objective
// closures (dexsuite/dex-retargeting@3f56141b: optimizer.py) evaluated at the given points, printed by upstream's
// unmodified code; gradients are listed in dof order 1, 0, 2, 3, 12, 13, 14, 15, 5, 4, 6, 7, 9, 8, 10, 11. The
// convergence tests are upstream's tests/test_optimizer.py on this hand.

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlopt.h>

#include "retarget/core/error.h"
#include "retarget/dexhand/optimizer.h"
#include "retarget/dexhand/retargeting_config.h"
#include "retarget/dexhand/seq_retargeting.h"
#include "tests/retarget/dex_test_util.h"

namespace tb::dex {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using namespace testing;  // NOLINT: the LEAP fixtures

// Upstream's values are printed to 7 significant digits (f to 10), and its inputs are float32.
constexpr double kPrintedTol = 1e-6;     // values printed with 6 decimals
constexpr double kPrinted7Tol = 1e-7;    // values printed with 7 decimals
constexpr double kObjectiveRelTol = 1e-6;
constexpr double kGradientTol = 1e-6;
// f at an exact solution: float32 inputs leave residuals of ~1e-8 m, so rho is ~1e-15.
constexpr double kExactSolutionObjective = 1e-12;
// Central differences of f (step 1e-7) against the analytic gradient: truncation ~1e-14, round-off ~1e-9.
constexpr double kFdStep = 1e-7;
constexpr double kFdTol = 1e-7;
// Upstream's convergence bound (tests/test_optimizer.py): mean error over 100 random reachable targets.
constexpr double kConvergenceTol = 1e-2;
constexpr int kConvergenceSamples = 100;
constexpr unsigned kSeed = 1;  // upstream's np.random.seed(1); our generator differs, the sampling rule does not
// One float32 rounding, relative.
constexpr double kFloat32RelTol = 1e-7;
// Solver-path dependent joint values (SLSQP's path depends on round-off; ours match upstream's to 3e-7 rad).
constexpr double kSolverPathTol = 1e-6;
// float32 rounding of a value of magnitude ~2 rad.
constexpr double kFloat32RoundingTol = 2.5e-7;
// Objective evaluations of a frame warm-started at the previous frame's solution of the same input (upstream: ~3).
constexpr int kWarmStartedEvaluations = 5;
// (lower + upper) / 2 against the printed midpoints.
constexpr double kMidpointTol = 1e-12;

RetargetingConfig Config(const std::string& file) { return LoadRetargetingConfig(LeapFile(file)); }

HandKinematics RightHand(bool dummy = false) {
  return HandKinematics::FromUrdfFile(LeapFile("leap_hand_right.urdf"), dummy);
}

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double value : values) v[i++] = value;
  return v;
}

double Objective(Optimizer& optimizer, const Eigen::VectorXd& x, Eigen::VectorXd* grad = nullptr) {
  std::vector<double> g(static_cast<std::size_t>(x.size()));
  const double f = optimizer.Evaluate({x.data(), static_cast<std::size_t>(x.size())},
                                      grad != nullptr ? std::span<double>(g) : std::span<double>());
  if (grad != nullptr) *grad = Eigen::Map<Eigen::VectorXd>(g.data(), x.size());
  return f;
}

void ExpectGradient(const Eigen::VectorXd& actual, const Eigen::VectorXd& expected, double tol) {
  ASSERT_EQ(actual.size(), expected.size());
  for (Eigen::Index i = 0; i < actual.size(); ++i) EXPECT_NEAR(actual[i], expected[i], tol) << "entry " << i;
}

// The gradient, less the regulariser, against central differences of f (which never holds the regulariser).
void ExpectGradientMatchesFiniteDifferences(Optimizer& optimizer, const Eigen::VectorXd& x,
                                            const Eigen::VectorXd& x_prev) {
  Eigen::VectorXd grad;
  Objective(optimizer, x, &grad);
  grad -= 2.0 * optimizer.normal_delta() * (x - x_prev.cast<float>().cast<double>());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd step = x;
    step[i] += kFdStep;
    const double plus = Objective(optimizer, step);
    step[i] -= 2 * kFdStep;
    const double minus = Objective(optimizer, step);
    EXPECT_NEAR(grad[i], (plus - minus) / (2 * kFdStep), kFdTol) << optimizer.target_joint_names()[i];
  }
}

// §13.1's human wrist -> tip vectors: the C2 fingertips / 1.6, as float32.
ReferenceRows VectorReference() {
  return Rows({{0.0827541, 0.0384987, 0.0451110},
               {0.0652754, 0.0285001, 0.0254565},
               {0.0652754, 0.0001251, 0.0253940},
               {0.0652703, -0.0282499, 0.0254039}});
}

// ---- rho ----

TEST(DexSmoothL1Test, IsTorchsSmoothL1NotHuber) {
  constexpr double beta = 0.02;
  EXPECT_EQ(SmoothL1(0.0, beta), 0.0);
  EXPECT_NEAR(SmoothL1(beta / 2, beta), (beta / 2) * (beta / 2) / (2 * beta), 1e-18);  // 0.0025
  EXPECT_NEAR(SmoothL1(beta, beta), beta / 2, 1e-18);
  EXPECT_NEAR(SmoothL1(2 * beta, beta), 1.5 * beta, 1e-18);
  EXPECT_NEAR(SmoothL1(-2 * beta, beta), 1.5 * beta, 1e-18);
  EXPECT_EQ(SmoothL1Derivative(0.0, beta), 0.0);
  EXPECT_NEAR(SmoothL1Derivative(beta / 2, beta), 0.5, 1e-15);
  EXPECT_EQ(SmoothL1Derivative(beta, beta), 1.0);
  EXPECT_EQ(SmoothL1Derivative(2 * beta, beta), 1.0);
  EXPECT_EQ(SmoothL1Derivative(-2 * beta, beta), -1.0);
  // Textbook Huber with delta = beta would be beta times larger.
  EXPECT_NEAR(SmoothL1(2 * beta, beta) * beta, beta * (2 * beta) - 0.5 * beta * beta, 1e-18);
}

// ---- goldens (§13) ----

TEST(DexOptimizerGoldenTest, VectorObjectiveAndGradient) {
  std::unique_ptr<Optimizer> optimizer = MakeOptimizer(Config("leap_hand_right.yml"), RightHand());
  ASSERT_EQ(optimizer->type(), RetargetingType::kVector);
  EXPECT_THAT(optimizer->target_joint_names(), ElementsAreArray(LeapDofOrder()));
  EXPECT_THAT(optimizer->human_origin_indices(), ElementsAre(0, 0, 0, 0));
  EXPECT_THAT(optimizer->human_task_indices(), ElementsAre(4, 8, 12, 16));
  const HandKinematics& hand = optimizer->kinematics();
  const Eigen::VectorXd c0 = InDofOrder(hand, kC0);
  const Eigen::VectorXd c1 = InDofOrder(hand, kC1);
  const Eigen::VectorXd c2 = InDofOrder(hand, kC2);
  optimizer->SetReference(VectorReference(), Eigen::VectorXd(), c1);

  Eigen::VectorXd grad;
  EXPECT_NEAR(Objective(*optimizer, c1, &grad), 3.386846788e-02, 3.386846788e-02 * kObjectiveRelTol);
  ExpectGradient(grad,
                 Vec({-0.0248471, -0.0002054, -0.0192399, -0.0111543, -0.0143255, 0.0062527, -0.0222366, -0.0129467,
                      -0.0248471, -0.0002054, -0.0192399, -0.0111543, -0.0248446, -0.0002054, -0.0192376, -0.0111544}),
                 kGradientTol);

  EXPECT_NEAR(Objective(*optimizer, c0, &grad), 1.863335717e-01, 1.863335717e-01 * kObjectiveRelTol);
  ExpectGradient(grad,
                 Vec({-0.0220020, -0.0002050, -0.0141933, -0.0116565, -0.0297197, -0.0078669, -0.0117641, -0.0072055,
                      -0.0220020, -0.0002050, -0.0141933, -0.0116565, -0.0220009, -0.0002050, -0.0141921, -0.0116565}),
                 kGradientTol);

  // C2 is an exact solution: f is ~0 although x != x_prev (the regulariser is not in f), and the gradient is the
  // regulariser's alone, 2 lambda (C2 - C1).
  EXPECT_LT(Objective(*optimizer, c2, &grad), kExactSolutionObjective);
  ExpectGradient(grad, 2 * 4e-3 * (c2 - c1), kGradientTol);
  ExpectGradient(grad.head(8), Vec({0.001936, 0, 0.002484, -0.000304, 0.00102, -0.003092, 0.0004, 0.00264}),
                 kGradientTol);
}

TEST(DexOptimizerGoldenTest, DexPilotObjectiveAndGradient) {
  RetargetingConfig config = Config("leap_hand_right_dexpilot.yml");
  auto optimizer = std::unique_ptr<DexPilotOptimizer>(
      static_cast<DexPilotOptimizer*>(MakeOptimizer(config, RightHand()).release()));
  ASSERT_EQ(optimizer->type(), RetargetingType::kDexPilot);
  EXPECT_THAT(optimizer->human_origin_indices(), ElementsAre(8, 12, 16, 12, 16, 16, 0, 0, 0, 0));
  EXPECT_THAT(optimizer->human_task_indices(), ElementsAre(4, 4, 4, 8, 8, 12, 4, 8, 12, 16));

  std::vector<Eigen::Vector3d> keypoints(kNumHumanKeypoints, Eigen::Vector3d::Zero());
  keypoints[4] = {0.030, 0.030, 0.090};
  keypoints[8] = {0.030, 0.020, 0.108};
  keypoints[12] = {0.035, 0, 0.115};
  keypoints[16] = {0.035, -0.020, 0.105};
  ReferenceRows reference(10, 3);
  for (Eigen::Index k = 0; k < 10; ++k) {
    const auto i = static_cast<std::size_t>(k);
    reference.row(k) = (keypoints[static_cast<std::size_t>(optimizer->human_task_indices()[i])] -
                        keypoints[static_cast<std::size_t>(optimizer->human_origin_indices()[i])])
                           .transpose();
  }
  const std::vector<double> lengths = {0.0205913, 0.0393700, 0.0524404, 0.0217715, 0.0404228,
                                       0.0223607, 0.0994987, 0.1138596, 0.1202082, 0.1124722};
  for (Eigen::Index k = 0; k < 10; ++k) {
    EXPECT_NEAR(reference.row(k).norm(), lengths[static_cast<std::size_t>(k)], kPrinted7Tol);
  }

  const Eigen::VectorXd c1 = InDofOrder(optimizer->kinematics(), kC1);
  optimizer->SetReference(reference, Eigen::VectorXd(), c1);
  EXPECT_THAT(optimizer->projected(), ElementsAre(true, false, false, false, false, false));
  EXPECT_THAT(std::vector<double>(optimizer->weights().begin(), optimizer->weights().end()),
              ElementsAre(200, 1, 1, 1, 1, 1, 10, 10, 10, 10));
  EXPECT_NEAR(optimizer->reference_vectors()(0, 0), 0.0, kPrinted7Tol);
  EXPECT_NEAR(optimizer->reference_vectors()(0, 1), 0.0000486, kPrinted7Tol);
  EXPECT_NEAR(optimizer->reference_vectors()(0, 2), -0.0000874, kPrinted7Tol);
  for (Eigen::Index k = 1; k < 10; ++k) {
    for (Eigen::Index c = 0; c < 3; ++c) EXPECT_NEAR(optimizer->reference_vectors()(k, c), 1.6 * reference(k, c), 1e-8);
  }

  Eigen::VectorXd grad;
  EXPECT_NEAR(Objective(*optimizer, c1, &grad), 1.261197371, 1.261197371 * kObjectiveRelTol);
  ExpectGradient(grad,
                 Vec({-1.3081875, 0.6081282, -0.6075434, -0.1719956, -1.4347894, 0.4070840, -1.9514191, -1.1433176,
                      0.0953370, 0.0037629, 0.0403383, 0.0085016, 0.0679156, 0.0150765, 0.0214553, -0.0013966}),
                 kGradientTol);
}

TEST(DexOptimizerGoldenTest, PositionObjectiveAndGradient) {
  RetargetingConfig config = Config("leap_hand_right_position.yml");
  config.add_dummy_free_joint = false;
  std::unique_ptr<Optimizer> optimizer = MakeOptimizer(config, RightHand());
  ASSERT_EQ(optimizer->type(), RetargetingType::kPosition);
  EXPECT_THAT(optimizer->human_task_indices(), ElementsAre(4, 8, 12, 16, 2, 6, 10, 14));
  // The targets are the C2 positions of the eight links (upstream's run took them from forward kinematics; the
  // printed 6-decimal values would move f by ~3e-8).
  const ReferenceRows printed = Rows({{0.132407, 0.061598, 0.072178},
                                      {0.104441, 0.045600, 0.040730},
                                      {0.104441, 0.000200, 0.040630},
                                      {0.104433, -0.045200, 0.040646},
                                      {0.041472, 0.063782, 0.023887},
                                      {0.068481, 0.060800, 0.109495},
                                      {0.068481, 0.015400, 0.109395},
                                      {0.068481, -0.030000, 0.109405}});
  HandKinematics hand = RightHand();
  hand.ForwardKinematics(InDofOrder(hand, kC2));
  ReferenceRows targets(8, 3);
  for (Eigen::Index r = 0; r < 8; ++r) {
    targets.row(r) = hand.LinkPosition(hand.FindLink((*config.target_link_names)[static_cast<std::size_t>(r)], "test"))
                         .transpose();
    for (Eigen::Index c = 0; c < 3; ++c) EXPECT_NEAR(targets(r, c), printed(r, c), kPrintedTol) << r;
  }
  const Eigen::VectorXd c1 = InDofOrder(optimizer->kinematics(), kC1);
  optimizer->SetReference(targets, Eigen::VectorXd(), c1);
  Eigen::VectorXd grad;
  EXPECT_NEAR(Objective(*optimizer, c1, &grad), 7.305346150e-03, 7.305346150e-03 * kObjectiveRelTol);
  ExpectGradient(grad,
                 Vec({-0.0064117, -0.0000005, -0.0044198, -0.0028048, -0.0039987, 0.0013761, -0.0056994, -0.0033685,
                      -0.0064117, -0.0000005, -0.0044198, -0.0028048, -0.0064112, -0.0000005, -0.0044194, -0.0028048}),
                 kGradientTol);
}

RetargetingConfig MimicConfig() {
  RetargetingConfig config = Config("leap_hand_right.yml");
  config.target_joint_names = std::vector<std::string>{"0", "1", "2", "4", "5", "6", "8", "9", "10", "12", "13", "14", "15"};
  return config;
}

TEST(DexOptimizerGoldenTest, MimicObjectiveGradientAndExpansion) {
  SeqRetargeting retargeting(MakeOptimizer(MimicConfig(), LeapRightWithMimicsKinematics()), MimicConfig());
  Optimizer& optimizer = retargeting.optimizer();
  EXPECT_TRUE(optimizer.fixed_dofs().empty());  // the mimic joints are the adaptor's, not fixed
  ASSERT_EQ(optimizer.mimic_joints().size(), 3u);
  const Eigen::VectorXd x0 = retargeting.warm_start();
  ExpectGradient(x0, Vec({0, 0.958, 0.6895, 0, 0.958, 0.6895, 0, 0.958, 0.6895, 0.8725, 0.9865, 0.35, 0.27}), 1e-12);

  optimizer.SetReference(VectorReference(), Eigen::VectorXd(), x0);
  Eigen::VectorXd grad;
  EXPECT_NEAR(Objective(optimizer, x0, &grad), 4.213057161e-02, 4.213057161e-02 * kObjectiveRelTol);
  ExpectGradient(grad,
                 Vec({-0.0002098, -0.0248060, -0.0293824, -0.0002098, -0.0248060, -0.0293824, -0.0002098, -0.0248035,
                      -0.0293801, -0.0143255, 0.0062527, -0.0222365, -0.0129467}),
                 kGradientTol);
  ExpectGradientMatchesFiniteDifferences(optimizer, x0, x0);

  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  const Eigen::VectorXd& q = retargeting.output();  // first frame: the filter passes it through
  const HandKinematics& hand = optimizer.kinematics();
  for (const auto& [mimic, source] : {std::pair{"3", "2"}, std::pair{"7", "6"}, std::pair{"11", "10"}}) {
    EXPECT_EQ(q[static_cast<Eigen::Index>(*hand.FindDof(mimic))],
              0.8 * q[static_cast<Eigen::Index>(*hand.FindDof(source))] + 0.05)
        << mimic;
  }
}

TEST(DexOptimizerErrorTest, MimicRules) {
  RetargetingConfig in_target = MimicConfig();
  in_target.target_joint_names->push_back("3");
  EXPECT_THAT([&] { MakeOptimizer(in_target, LeapRightWithMimicsKinematics()); },
              ThrowsMessage<Error>(HasSubstr("target_joint_names: joint '3' is a mimic joint (of '2'); a mimic joint "
                                             "follows its source and cannot be optimised")));
  RetargetingConfig source_fixed = MimicConfig();
  source_fixed.target_joint_names->erase(source_fixed.target_joint_names->begin() + 2);  // "2"
  EXPECT_THAT([&] { MakeOptimizer(source_fixed, LeapRightWithMimicsKinematics()); },
              ThrowsMessage<Error>(HasSubstr("mimic joint '3' follows '2', which is not in target_joint_names")));
  // With ignore_mimic_joint the mimic joints are fixed dofs the caller must feed.
  RetargetingConfig ignored = MimicConfig();
  ignored.ignore_mimic_joint = true;
  const std::unique_ptr<Optimizer> optimizer = MakeOptimizer(ignored, LeapRightWithMimicsKinematics());
  EXPECT_TRUE(optimizer->mimic_joints().empty());
  EXPECT_EQ(optimizer->fixed_dofs().size(), 3u);
  // A null target_joint_names means every dof but the mimic joints.
  RetargetingConfig all = MimicConfig();
  all.target_joint_names.reset();
  EXPECT_EQ(MakeOptimizer(all, LeapRightWithMimicsKinematics())->num_targets(), 13u);
}

TEST(DexOptimizerErrorTest, UnknownJointsAndLinks) {
  RetargetingConfig joint = Config("leap_hand_right.yml");
  joint.target_joint_names = std::vector<std::string>{"1", "thumb_tip"};
  EXPECT_THAT([&] { MakeOptimizer(joint, RightHand()); },
              ThrowsMessage<Error>(HasSubstr("leap_hand_right.yml: retargeting: target_joint_names: joint 'thumb_tip' "
                                             "is not a movable joint of")));
  RetargetingConfig link = Config("leap_hand_right.yml");
  (*link.target_task_link_names)[1] = "index_tip";
  EXPECT_THAT([&] { MakeOptimizer(link, RightHand()); },
              ThrowsMessage<Error>(HasSubstr("target_task_link_names: 'index_tip' is a joint of")));
  RetargetingConfig dummy = Config("leap_hand_right_position.yml");
  EXPECT_THAT([&] { MakeOptimizer(dummy, RightHand(/*dummy=*/false)); },
              ThrowsMessage<Error>(HasSubstr("add_dummy_free_joint is set but the kinematics")));
  std::unique_ptr<Optimizer> vector = MakeOptimizer(Config("leap_hand_right.yml"), RightHand());
  EXPECT_THAT([&] { vector->SetReference(ReferenceRows::Zero(3, 3), Eigen::VectorXd(), Eigen::VectorXd::Zero(16)); },
              ThrowsMessage<Error>(HasSubstr("the reference has 3 rows; this vector optimiser expects 4")));
  EXPECT_THAT([&] { vector->SetReference(VectorReference(), Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(16)); },
              ThrowsMessage<Error>(HasSubstr("2 fixed joint values given")));
}

TEST(DexOptimizerTest, DexPilotIgnoresHuberAndNormalDelta) {
  RetargetingConfig config = Config("leap_hand_right_dexpilot.yml");
  config.huber_delta = 0.5;
  config.normal_delta = 0.0;
  const std::unique_ptr<Optimizer> optimizer = MakeOptimizer(config, RightHand());
  EXPECT_EQ(optimizer->huber_delta(), kDexPilotHuberDelta);
  EXPECT_EQ(optimizer->normal_delta(), kDexPilotNormalDelta);
  EXPECT_EQ(optimizer->ftol_abs(), 1e-6);
  EXPECT_EQ(MakeOptimizer(Config("leap_hand_right.yml"), RightHand())->ftol_abs(), 1e-6);
  RetargetingConfig position = Config("leap_hand_right_position.yml");
  position.add_dummy_free_joint = false;
  EXPECT_EQ(MakeOptimizer(position, RightHand())->ftol_abs(), 1e-5);
}

TEST(DexOptimizerTest, DummyFreeJointAddsSixVariables) {
  const RetargetingConfig config = Config("leap_hand_right_position.yml");  // add_dummy_free_joint: True
  const std::unique_ptr<Optimizer> optimizer = MakeOptimizer(config, RightHand(/*dummy=*/true));
  EXPECT_EQ(optimizer->kinematics().num_dofs(), 22u);
  EXPECT_EQ(optimizer->num_targets(), 22u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_THAT(optimizer->target_joint_names()[i], HasSubstr("dummy"));
  // An explicit list gets the dummy joints prepended, as upstream's build() does.
  RetargetingConfig named = config;
  named.target_joint_names = LeapDofOrder();
  const std::unique_ptr<Optimizer> with_names = MakeOptimizer(named, RightHand(true));
  EXPECT_EQ(with_names->target_joint_names()[0], "dummy_x_translation_joint");
  EXPECT_EQ(with_names->num_targets(), 22u);
}

// ---- gradients against finite differences ----

TEST(DexOptimizerGradientTest, EveryTypeMatchesFiniteDifferences) {
  std::mt19937 random(kSeed);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (const char* file : {"leap_hand_right.yml", "leap_hand_right_dexpilot.yml", "leap_hand_right_position.yml"}) {
    const RetargetingConfig config = Config(file);
    std::unique_ptr<Optimizer> optimizer = MakeOptimizer(config, RightHand(config.add_dummy_free_joint));
    const auto n = static_cast<Eigen::Index>(optimizer->num_targets());
    ReferenceRows reference = ReferenceRows::Zero(static_cast<Eigen::Index>(optimizer->num_reference_rows()), 3);
    for (Eigen::Index r = 0; r < reference.rows(); ++r) {
      reference.row(r) = Eigen::RowVector3d(0.05 + 0.05 * noise(random), 0.05 * noise(random), 0.1 + 0.05 * noise(random));
    }
    const SeqRetargeting limits(MakeOptimizer(config, RightHand(config.add_dummy_free_joint)), config);
    for (int sample = 0; sample < 5; ++sample) {
      Eigen::VectorXd x = 0.5 * (limits.lower_limits() + limits.upper_limits());
      for (Eigen::Index i = 0; i < n; ++i) x[i] += noise(random);
      Eigen::VectorXd x_prev = x;
      for (Eigen::Index i = 0; i < n; ++i) x_prev[i] += noise(random);
      optimizer->SetReference(reference, Eigen::VectorXd(), x);
      ExpectGradientMatchesFiniteDifferences(*optimizer, x, x);  // x = x_prev: no regulariser in the gradient
      optimizer->SetReference(reference, Eigen::VectorXd(), x_prev);
      ExpectGradientMatchesFiniteDifferences(*optimizer, x, x_prev);
    }
  }
}

// ---- DexPilot's vector layout and pinch state ----

TEST(DexPilotTest, VectorLayoutForTwoToFiveFingers) {
  const std::vector<std::string> tips = {"thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head", "dip"};
  for (std::size_t n = 2; n <= 5; ++n) {
    RetargetingConfig config = Config("leap_hand_right_dexpilot.yml");
    config.finger_tip_link_names = std::vector<std::string>(tips.begin(), tips.begin() + static_cast<std::ptrdiff_t>(n));
    const auto optimizer = std::unique_ptr<DexPilotOptimizer>(
        static_cast<DexPilotOptimizer*>(MakeOptimizer(config, RightHand()).release()));
    const std::size_t pairs = n * (n - 1) / 2;
    EXPECT_EQ(optimizer->num_pairs(), pairs);
    ASSERT_EQ(optimizer->num_reference_rows(), pairs + n);
    std::vector<int> origin;
    std::vector<int> task;
    for (std::size_t i = 1; i < n; ++i) {
      for (std::size_t j = i + 1; j <= n; ++j) {
        origin.push_back(static_cast<int>(4 * j));
        task.push_back(static_cast<int>(4 * i));
      }
    }
    for (std::size_t i = 1; i <= n; ++i) {
      origin.push_back(0);
      task.push_back(static_cast<int>(4 * i));
    }
    EXPECT_EQ(optimizer->human_origin_indices(), origin) << n;
    EXPECT_EQ(optimizer->human_task_indices(), task) << n;
    // Each wrist vector weighs P + n (the upstream comment's "10" holds for 4 fingers only).
    optimizer->SetReference(ReferenceRows::Constant(static_cast<Eigen::Index>(pairs + n), 3, 0.1), Eigen::VectorXd(),
                            Eigen::VectorXd::Zero(16));
    EXPECT_EQ(optimizer->weights()[static_cast<Eigen::Index>(pairs)], static_cast<double>(pairs + n)) << n;
  }
}

// The pair vectors of a LEAP DexPilot reference with the thumb-index, thumb-middle and index-middle lengths given
// (every other pair and the wrist vectors far apart).
ReferenceRows PinchReference(double thumb_index, double thumb_middle = 0.08, double index_middle = 0.08) {
  ReferenceRows reference = ReferenceRows::Zero(10, 3);
  reference.row(0) = Eigen::RowVector3d(0, thumb_index, 0);
  reference.row(1) = Eigen::RowVector3d(0, thumb_middle, 0);
  reference.row(2) = Eigen::RowVector3d(0, 0.1, 0);
  reference.row(3) = Eigen::RowVector3d(0, 0, index_middle);
  reference.row(4) = Eigen::RowVector3d(0, 0, 0.1);
  reference.row(5) = Eigen::RowVector3d(0, 0, 0.1);
  for (Eigen::Index k = 6; k < 10; ++k) reference.row(k) = Eigen::RowVector3d(0.1, 0, 0.1);
  return reference;
}

TEST(DexPilotTest, ThumbPairHysteresis) {
  const auto optimizer = std::unique_ptr<DexPilotOptimizer>(static_cast<DexPilotOptimizer*>(
      MakeOptimizer(Config("leap_hand_right_dexpilot.yml"), RightHand()).release()));
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(16);
  std::vector<bool> seen;
  for (double d : {0.040, 0.025, 0.045, 0.055, 0.020}) {
    optimizer->SetReference(PinchReference(d), Eigen::VectorXd(), x);
    seen.push_back(optimizer->projected()[0]);
  }
  EXPECT_THAT(seen, ElementsAre(false, true, true, false, true));
  // The projected thumb pair: weight 200 and a 0.1 mm target along the human direction (upstream's
  // v / (|v| + 1e-6) * 1e-4), not scaled.
  EXPECT_EQ(optimizer->weights()[0], 200.0);
  EXPECT_NEAR(optimizer->reference_vectors().row(0).norm(), 1e-4 * 0.020 / (0.020 + 1e-6), kFloat32RelTol * 1e-4);
}

TEST(DexPilotTest, OtherPairNeedsBothThumbPairsAndALiteralGate) {
  RetargetingConfig config = Config("leap_hand_right_dexpilot.yml");
  config.project_dist = 0.04;  // the other-pair gate stays 0.03 whatever project_dist is
  const auto optimizer = std::unique_ptr<DexPilotOptimizer>(
      static_cast<DexPilotOptimizer*>(MakeOptimizer(config, RightHand()).release()));
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(16);
  optimizer->SetReference(PinchReference(0.02, 0.02, 0.025), Eigen::VectorXd(), x);
  EXPECT_THAT(optimizer->projected(), ElementsAre(true, true, false, true, false, false));
  EXPECT_EQ(optimizer->weights()[3], 400.0);
  // Kept apart at 3 cm, unscaled.
  EXPECT_NEAR(optimizer->reference_vectors().row(3).norm(), 0.03 * 0.025 / (0.025 + 1e-6), kFloat32RelTol * 0.03);
  optimizer->SetReference(PinchReference(0.02, 0.02, 0.035), Eigen::VectorXd(), x);  // 0.035 < project_dist, > 0.03
  EXPECT_FALSE(optimizer->projected()[3]);
  EXPECT_EQ(optimizer->weights()[3], 1.0);
  optimizer->SetReference(PinchReference(0.02, 0.06, 0.025), Eigen::VectorXd(), x);  // thumb-middle released
  EXPECT_FALSE(optimizer->projected()[1]);
  EXPECT_FALSE(optimizer->projected()[3]);
}

// ---- SeqRetargeting: warm start, bounds, filter, convergence ----

TEST(DexSeqRetargetingTest, FilterAndWarmStartOverThreeFrames) {
  const RetargetingConfig config = Config("leap_hand_right.yml");  // alpha 0.2
  SeqRetargeting retargeting = SeqRetargeting::Build(config);
  const Eigen::VectorXd c1 = InDofOrder(retargeting.kinematics(), kC1);
  ExpectGradient(retargeting.warm_start(), c1, kMidpointTol);  // the first frame starts at the limit midpoints

  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  EXPECT_EQ(retargeting.last_report().nlopt_result, NLOPT_FTOL_REACHED);
  const double raw1 = retargeting.last_qpos()[0];  // joint "1"
  EXPECT_NEAR(raw1, 1.2224298, kSolverPathTol);
  EXPECT_EQ(retargeting.output()[0], raw1);  // frame 1: the filter passes it through

  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  EXPECT_EQ(retargeting.warm_start()[0], raw1);  // warm start: the raw solution, not the filtered output
  const double raw2 = retargeting.last_qpos()[0];
  EXPECT_NEAR(raw2, 1.2375556, kSolverPathTol);  // the regulariser keeps moving it on an identical frame
  EXPECT_NEAR(retargeting.output()[0], raw1 + 0.2 * (raw2 - raw1), 1e-12);
  EXPECT_NEAR(retargeting.output()[0], 1.2254549, kSolverPathTol);
  EXPECT_EQ(retargeting.last_report().nlopt_result, NLOPT_FTOL_REACHED);
  // A third identical frame starts next to its solution: upstream needed about 3 evaluations.
  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  EXPECT_LE(retargeting.last_report().evaluations, kWarmStartedEvaluations);
  EXPECT_EQ(retargeting.last_report().nlopt_result, NLOPT_FTOL_REACHED);

  // reset(): warm start back to the midpoints; the filter keeps its state.
  retargeting.Reset();
  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  ExpectGradient(retargeting.warm_start(), c1, kMidpointTol);
  EXPECT_TRUE(retargeting.filter().initialised());
  EXPECT_NE(retargeting.output()[0], retargeting.last_qpos()[0]);
}

TEST(DexSeqRetargetingTest, SolutionsStayWithinTheWidenedLimitsAndWarmStartIsClipped) {
  const RetargetingConfig config = Config("leap_hand_right.yml");
  SeqRetargeting retargeting = SeqRetargeting::Build(config);
  // Fingertips far out of reach: the solution presses against the bounds.
  const ReferenceRows reach = Rows({{-0.2, 0.3, 0.0}, {-0.2, 0.3, -0.1}, {-0.2, -0.3, -0.1}, {-0.2, -0.3, 0.2}});
  for (int frame = 0; frame < 5; ++frame) {
    ASSERT_TRUE(retargeting.Retarget(reach));
    const Eigen::VectorXd& x = retargeting.last_qpos();
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      // The solution is returned as float32 (upstream's), which may round past the bound by 1e-7.
      EXPECT_GE(x[i], retargeting.lower_limits()[i] - kJointLimitMargin - kFloat32RoundingTol);
      EXPECT_LE(x[i], retargeting.upper_limits()[i] + kJointLimitMargin + kFloat32RoundingTol);
    }
  }
  Eigen::VectorXd outside = InDofOrder(retargeting.kinematics(), kC1);
  outside[0] = 5.0;    // joint "1", upper limit 2.23
  outside[1] = -5.0;   // joint "0", lower limit -1.047
  retargeting.SetQpos(outside);
  ASSERT_TRUE(retargeting.Retarget(VectorReference()));
  EXPECT_EQ(retargeting.warm_start()[0], 2.23);
  EXPECT_EQ(retargeting.warm_start()[1], -1.047);
}

TEST(DexSeqRetargetingTest, NoJointLimitsStartsAtZero) {
  RetargetingConfig config = Config("leap_hand_right.yml");
  config.has_joint_limits = false;
  SeqRetargeting retargeting = SeqRetargeting::Build(config);
  EXPECT_EQ(retargeting.warm_start(), Eigen::VectorXd::Zero(16));
  EXPECT_TRUE(retargeting.Retarget(VectorReference()));
}

TEST(DexLowPassFilterTest, UpstreamsRule) {
  LowPassFilter filter(2, 0.25);
  EXPECT_EQ(filter.Next(Vec({1.0, -1.0})), Vec({1.0, -1.0}));  // y1 = q1
  EXPECT_EQ(filter.Next(Vec({3.0, 1.0})), Vec({1.5, -0.5}));   // y2 = y1 + alpha (q2 - y1)
  filter.set_alpha(1.0);
  EXPECT_EQ(filter.Next(Vec({0.3, 0.7})), Vec({0.3, 0.7}));  // pass-through, exactly
  filter.set_alpha(0.0);
  EXPECT_EQ(filter.Next(Vec({9.0, 9.0})), Vec({0.3, 0.7}));  // frozen
  filter.Reset();
  EXPECT_EQ(filter.Next(Vec({9.0, 9.0})), Vec({9.0, 9.0}));
  EXPECT_THAT([&] { filter.set_alpha(1.5); }, ThrowsMessage<Error>(HasSubstr("alpha must be in [0, 1], got 1.5")));
  // Outside [0, 1] upstream has no filter: alpha 1 gives the same output.
  EXPECT_EQ(EffectiveLowPassAlpha(-1.0), 1.0);
  EXPECT_EQ(EffectiveLowPassAlpha(2.0), 1.0);
  EXPECT_EQ(EffectiveLowPassAlpha(0.2), 0.2);
}

// Upstream's tests/test_optimizer.py on the LEAP Hand: 100 reachable targets (forward kinematics of random joints
// within the limits), the warm start 0.5 rad of noise away (clipped 1e-5 inside the limits), lambda = 0, the error
// measured on the raw solution (upstream calls the optimiser directly, or runs with no filter).
double MeanConvergenceError(const char* file) {
  RetargetingConfig config = Config(file);
  config.normal_delta = 0.0;
  config.scaling_factor = 1.0;
  SeqRetargeting retargeting = SeqRetargeting::Build(config);
  Optimizer& optimizer = retargeting.optimizer();
  HandKinematics hand = HandKinematics::FromUrdfFile(config.urdf_path, config.add_dummy_free_joint);
  const auto n = static_cast<Eigen::Index>(hand.num_dofs());
  std::mt19937 random(kSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);

  // The links whose positions make each reference row (origin, task), as the optimiser reads them.
  std::vector<kin::LinkIndex> origin_links;
  std::vector<kin::LinkIndex> task_links;
  if (config.type == RetargetingType::kVector) {
    for (std::size_t i = 0; i < config.target_task_link_names->size(); ++i) {
      origin_links.push_back(hand.FindLink((*config.target_origin_link_names)[i], "test"));
      task_links.push_back(hand.FindLink((*config.target_task_link_names)[i], "test"));
    }
  } else if (config.type == RetargetingType::kDexPilot) {
    std::vector<kin::LinkIndex> l = {hand.FindLink(*config.wrist_link_name, "test")};
    for (const std::string& tip : *config.finger_tip_link_names) l.push_back(hand.FindLink(tip, "test"));
    for (std::size_t k = 0; k < optimizer.num_reference_rows(); ++k) {
      origin_links.push_back(l[static_cast<std::size_t>(optimizer.human_origin_indices()[k] / 4)]);
      task_links.push_back(l[static_cast<std::size_t>(optimizer.human_task_indices()[k] / 4)]);
    }
  } else {
    for (const std::string& name : *config.target_link_names) task_links.push_back(hand.FindLink(name, "test"));
  }
  const auto rows = static_cast<Eigen::Index>(task_links.size());
  const auto vector_of = [&](Eigen::Index r) {
    const Eigen::Vector3d task = hand.LinkPosition(task_links[static_cast<std::size_t>(r)]);
    return origin_links.empty() ? task : Eigen::Vector3d(task - hand.LinkPosition(origin_links[static_cast<std::size_t>(r)]));
  };

  double total = 0.0;
  for (int sample = 0; sample < kConvergenceSamples; ++sample) {
    Eigen::VectorXd q(n);
    Eigen::VectorXd warm(n);
    for (Eigen::Index d = 0; d < n; ++d) {
      const double lo = hand.lower_limits()[d];
      const double hi = hand.upper_limits()[d];
      q[d] = lo + unit(random) * (hi - lo);
      warm[d] = std::clamp(q[d] + noise(random), lo + 1e-5, hi - 1e-5);
    }
    hand.ForwardKinematics(q);
    ReferenceRows reference(rows, 3);
    for (Eigen::Index r = 0; r < rows; ++r) reference.row(r) = vector_of(r).transpose();
    retargeting.SetQpos(warm);
    EXPECT_TRUE(retargeting.Retarget(reference)) << file << " sample " << sample;
    EXPECT_GT(retargeting.last_report().nlopt_result, 0);
    Eigen::VectorXd solved(n);
    optimizer.FullConfiguration(retargeting.last_qpos(), Eigen::VectorXd(), solved);
    hand.ForwardKinematics(solved);
    double error = 0.0;
    for (Eigen::Index r = 0; r < rows; ++r) error += (vector_of(r) - reference.row(r).transpose()).norm();
    total += error / static_cast<double>(rows);
  }
  return total / kConvergenceSamples;
}

TEST(DexConvergenceTest, VectorReachesRandomReachableTargets) {
  EXPECT_LT(MeanConvergenceError("leap_hand_right.yml"), kConvergenceTol);
}

TEST(DexConvergenceTest, DexPilotReachesRandomReachableTargets) {
  // Upstream's own test overrides normal_delta too, which DexPilot ignores; pinches (projected pairs) are rare here.
  EXPECT_LT(MeanConvergenceError("leap_hand_right_dexpilot.yml"), kConvergenceTol);
}

TEST(DexConvergenceTest, PositionReachesRandomReachableTargets) {
  EXPECT_LT(MeanConvergenceError("leap_hand_right_position.yml"), kConvergenceTol);
}

TEST(DexConvergenceTest, LeftHandVector) { EXPECT_LT(MeanConvergenceError("leap_hand_left.yml"), kConvergenceTol); }

}  // namespace
}  // namespace tb::dex
