// teleopbench_bench: per-frame cost of the dexterous-hand retargeters on the shipped LEAP Hand.
//
// The hand moves smoothly: its human keypoints are the LEAP fingertips at joint angles sweeping sinusoidally about
// the limit midpoints (so every target is reachable), divided by the config's scaling factor, and written into an
// OpenXR hand each frame. Every solve is warm-started by the previous frame's, as in teleoperation.
//
//   BM_DexHandStep/<config>          one frame of a one-node DexHandRetargeter graph (keypoints, SLSQP, filter)
//   BM_DexBiManualStep               one frame of DexBiManualRetargeter, both hands moving (vector configs)
//   BM_DexSolve/<config>/<gradient>  SeqRetargeting::Retarget alone, with the analytic gradient or one by forward
//                                    differences of f (n + 1 objective evaluations per gradient, the regulariser
//                                    added as upstream), so the two are compared in the same run
//
// Each reports the median and p99 of the per-frame time (median_us, p99_us, from a clock read around every
// frame), objective evaluations per frame (evals_per_frame; BM_DexSolve also mean_f, the objective at the solution,
// so the two gradients are seen to reach the same solutions) and allocs_per_iter in teleopbench's code. NLopt's own
// mallocs are not counted (libnlopt is a shared library, out of reach of the counter's malloc wrap); the README gives
// them, counted with heaptrack: one malloc and one free per solve, SLSQP's work array in nlopt_slsqp.

#include <nlopt.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "retarget/dexhand/hand_frames.h"
#include "retarget/dexhand/seq_retargeting.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/dex_hand_retargeter.h"
#include "tests/bench/bench_support.h"

namespace tb::retarget {
namespace {

using tb::testing::AllocationCounter;

constexpr std::size_t kMotionFrames = 2000;   // the sweep repeats after this many frames (about 22 s at 90 Hz)
constexpr std::size_t kMaxTimedFrames = 1 << 20;
constexpr double kSweepRad = 0.35;            // amplitude of each joint's sinusoid about its midpoint

std::string LeapFile(const std::string& name) { return std::string(TB_SOURCE_DIR) + "/scenes/hands/leap_hand/" + name; }

const std::array<double, 9> kLeapTransform = {0, -1, 0, -1, 0, 0, 0, 0, -1};

// The 21 human keypoints (base frame) of each frame of the sweep, for one hand's vector config.
std::vector<Eigen::Matrix<double, dex::kNumKeypoints, 3>> Sweep(const std::string& side, double scaling) {
  dex::HandKinematics hand = dex::HandKinematics::FromUrdfFile(LeapFile("leap_hand_" + side + ".urdf"), false);
  const char* tips[] = {"thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head"};
  std::vector<Eigen::Matrix<double, dex::kNumKeypoints, 3>> frames;
  const auto n = static_cast<Eigen::Index>(hand.num_dofs());
  for (std::size_t f = 0; f < kMotionFrames; ++f) {
    Eigen::VectorXd q(n);
    for (Eigen::Index d = 0; d < n; ++d) {
      const double mid = 0.5 * (hand.lower_limits()[d] + hand.upper_limits()[d]);
      const auto harmonic = static_cast<double>(1 + d % 3);  // joints sweep at 1, 2 or 3 cycles per sweep
      const double phase = 2 * std::numbers::pi * static_cast<double>(f) / static_cast<double>(kMotionFrames);
      q[d] = mid + kSweepRad * std::sin(phase * harmonic + 0.7 * static_cast<double>(d));
    }
    hand.ForwardKinematics(q);
    Eigen::Matrix<double, dex::kNumKeypoints, 3> k = Eigen::Matrix<double, dex::kNumKeypoints, 3>::Zero();
    const Eigen::Vector3d base = hand.LinkPosition(hand.FindLink("base", "bench"));
    for (int t = 0; t < 4; ++t) {
      k.row(4 * (t + 1)) = ((hand.LinkPosition(hand.FindLink(tips[t], "bench")) - base) / scaling).transpose();
    }
    frames.push_back(k);
  }
  return frames;
}

// An OpenXR hand at the world origin, identity wrist: joint = T k (upstream's target = k . R . T with R = I).
void WriteHand(GroupBuffer& hand, const Eigen::Matrix<double, dex::kNumKeypoints, 3>& k) {
  const Eigen::Matrix3d T = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(kLeapTransform.data());
  std::span<float> positions = hand.mutable_array<float>(kHandJointPositions);
  std::span<float> orientations = hand.mutable_array<float>(kHandJointOrientations);
  std::span<std::uint8_t> valid = hand.mutable_array<std::uint8_t>(kHandJointValid);
  std::fill(positions.begin(), positions.end(), 0.0f);
  for (std::size_t j = 0; j < kNumHandJoints; ++j) {
    orientations[4 * j] = orientations[4 * j + 1] = orientations[4 * j + 2] = 0.0f;
    orientations[4 * j + 3] = 1.0f;
    valid[j] = 1;
  }
  for (std::size_t i = 0; i < dex::kNumKeypoints; ++i) {
    const Eigen::Vector3d p = T * k.row(static_cast<Eigen::Index>(i)).transpose();
    const std::size_t joint = dex::kOpenXrJointOfKeypoint[i];
    for (int c = 0; c < 3; ++c) positions[3 * joint + static_cast<std::size_t>(c)] = static_cast<float>(p[c]);
  }
}

// Per-frame times, recorded into a buffer sized before timing, reported as median and p99.
class FrameTimes {
 public:
  explicit FrameTimes(benchmark::State& state) : state_(state), times_(kMaxTimedFrames) {}
  ~FrameTimes() {
    const std::size_t n = std::min(count_, times_.size());
    if (n == 0) return;
    std::vector<double> sorted(times_.begin(), times_.begin() + static_cast<std::ptrdiff_t>(n));
    std::sort(sorted.begin(), sorted.end());
    state_.counters["median_us"] = sorted[n / 2];
    state_.counters["p99_us"] = sorted[std::min(n - 1, n * 99 / 100)];
  }
  void Add(std::chrono::steady_clock::duration d) {
    times_[count_++ % times_.size()] = std::chrono::duration<double, std::micro>(d).count();
  }

 private:
  benchmark::State& state_;
  std::vector<double> times_;
  std::size_t count_ = 0;
};

struct Config {
  const char* label;
  const char* yml;
};
const Config kConfigs[] = {{"vector", "leap_hand_right.yml"}, {"DexPilot", "leap_hand_right_dexpilot.yml"}};

void BM_DexHandStep(benchmark::State& state) {
  const Config& config = kConfigs[state.range(0)];
  state.SetLabel(config.label);
  GraphBuilder builder;
  NodeHandle node = builder.Add<DexHandRetargeter>(
      "hand", DexHandRetargeterConfig{.hand_retargeting_config = LeapFile(config.yml),
                                      .handtracking_to_baselink_frame_transform = kLeapTransform,
                                      .hand_side = "right"});
  Graph graph = std::move(builder).Build(OutputCombiner({{"joints", node.Output("hand_joints")}}));
  const auto& retargeter = static_cast<const DexHandRetargeter&>(graph.FindNode("hand"));
  const LeafInputId leaf = graph.FindLeafInput("hand", "hand_right");
  const auto sweep = Sweep("right", retargeter.retargeting().optimizer().scaling_factor());
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  WriteHand(graph.leaf_input(leaf), sweep[0]);
  graph.Compute(context);  // warm-up
  std::size_t frame = 1;
  double evaluations = 0;
  FrameTimes times(state);
  {
    AllocationCounter allocations(state);  // reads its count before the counters below are added
    for (auto _ : state) {
      WriteHand(graph.leaf_input(leaf), sweep[frame++ % kMotionFrames]);
      const auto start = std::chrono::steady_clock::now();
      graph.Compute(context);
      times.Add(std::chrono::steady_clock::now() - start);
      evaluations += retargeter.retargeting().last_report().evaluations;
      benchmark::DoNotOptimize(graph.output(GraphOutputId{0}).float_at(0));
    }
  }
  state.counters["evals_per_frame"] = benchmark::Counter(evaluations, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_DexHandStep)->DenseRange(0, 1)->Unit(benchmark::kMicrosecond);

void BM_DexBiManualStep(benchmark::State& state) {
  std::vector<std::string> targets;
  for (int j = 0; j < 16; ++j) targets.push_back(std::to_string(j));
  const auto side = [](const std::string& s) {
    return DexHandRetargeterConfig{.hand_retargeting_config = LeapFile("leap_hand_" + s + ".yml"),
                                   .handtracking_to_baselink_frame_transform = kLeapTransform};
  };
  GraphBuilder builder;
  NodeHandle node = builder.Add<DexBiManualRetargeter>("hands", side("left"), side("right"), targets);
  Graph graph = std::move(builder).Build(OutputCombiner({{"joints", node.Output("hand_joints")}}));
  const LeafInputId left = graph.FindLeafInput("hands", "hand_left");
  const LeafInputId right = graph.FindLeafInput("hands", "hand_right");
  const auto left_sweep = Sweep("left", 1.6);
  const auto right_sweep = Sweep("right", 1.6);
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  WriteHand(graph.leaf_input(left), left_sweep[0]);
  WriteHand(graph.leaf_input(right), right_sweep[0]);
  graph.Compute(context);
  std::size_t frame = 1;
  FrameTimes times(state);
  AllocationCounter allocations(state);
  for (auto _ : state) {
    WriteHand(graph.leaf_input(left), left_sweep[frame % kMotionFrames]);
    WriteHand(graph.leaf_input(right), right_sweep[(frame + kMotionFrames / 3) % kMotionFrames]);
    ++frame;
    const auto start = std::chrono::steady_clock::now();
    graph.Compute(context);
    times.Add(std::chrono::steady_clock::now() - start);
    benchmark::DoNotOptimize(graph.output(GraphOutputId{0}).float_at(0));
  }
}
BENCHMARK(BM_DexBiManualStep)->Unit(benchmark::kMicrosecond);

// SLSQP on the same objective with a forward-difference gradient instead of the analytic one.
struct FiniteDifferenceSolver {
  dex::Optimizer* optimizer;
  Eigen::VectorXd x_prev;
  std::vector<double> step;  // scratch
  int evaluations = 0;
  static constexpr double kStep = 1e-7;

  static double Objective(unsigned n, const double* x, double* grad, void* data) {
    auto* self = static_cast<FiniteDifferenceSolver*>(data);
    const std::span<const double> at(x, n);
    const double f = self->optimizer->Evaluate(at, {});
    ++self->evaluations;
    if (grad == nullptr) return f;
    std::copy(x, x + n, self->step.begin());
    for (unsigned i = 0; i < n; ++i) {
      self->step[i] = x[i] + kStep;
      grad[i] = (self->optimizer->Evaluate(self->step, {}) - f) / kStep +
                2.0 * self->optimizer->normal_delta() * (x[i] - self->x_prev[i]);
      self->step[i] = x[i];
      ++self->evaluations;
    }
    return f;
  }
};

void BM_DexSolve(benchmark::State& state) {
  const Config& config = kConfigs[state.range(0)];
  const bool analytic = state.range(1) == 0;
  state.SetLabel(std::string(config.label) + (analytic ? "/analytic" : "/finite_difference"));
  const dex::RetargetingConfig retargeting_config = dex::LoadRetargetingConfig(LeapFile(config.yml));
  dex::SeqRetargeting retargeting = dex::SeqRetargeting::Build(retargeting_config);
  dex::Optimizer& optimizer = retargeting.optimizer();
  const auto sweep = Sweep("right", optimizer.scaling_factor());
  const auto rows = static_cast<Eigen::Index>(optimizer.num_reference_rows());
  dex::ReferenceRows reference(rows, 3);
  const auto fill = [&](std::size_t f) {
    for (Eigen::Index r = 0; r < rows; ++r) {
      const auto i = static_cast<std::size_t>(r);
      reference.row(r) = sweep[f % kMotionFrames].row(optimizer.human_task_indices()[i]) -
                         sweep[f % kMotionFrames].row(optimizer.human_origin_indices()[i]);
    }
  };

  const auto n = static_cast<unsigned>(optimizer.num_targets());
  FiniteDifferenceSolver fd{&optimizer, Eigen::VectorXd::Zero(n), std::vector<double>(n), 0};
  nlopt_opt fd_opt = nlopt_create(NLOPT_LD_SLSQP, n);
  nlopt_set_ftol_abs(fd_opt, optimizer.ftol_abs());
  nlopt_set_maxeval(fd_opt, dex::kMaxEvaluations);
  const Eigen::VectorXd lower = retargeting.lower_limits().array() - dex::kJointLimitMargin;
  const Eigen::VectorXd upper = retargeting.upper_limits().array() + dex::kJointLimitMargin;
  nlopt_set_lower_bounds(fd_opt, lower.data());
  nlopt_set_upper_bounds(fd_opt, upper.data());
  nlopt_set_min_objective(fd_opt, &FiniteDifferenceSolver::Objective, &fd);
  Eigen::VectorXd x = 0.5 * (retargeting.lower_limits() + retargeting.upper_limits());

  fill(0);
  retargeting.Retarget(reference);
  std::size_t frame = 1;
  double evaluations = 0;
  double residual = 0;
  FrameTimes times(state);
  {
    AllocationCounter allocations(state);  // reads its count before the counters below are added
    for (auto _ : state) {
      fill(frame++);
      const auto start = std::chrono::steady_clock::now();
      if (analytic) {
        retargeting.Retarget(reference);
        evaluations += retargeting.last_report().evaluations;
      } else {
        fd.x_prev = x.cast<float>().cast<double>();
        optimizer.SetReference(reference, Eigen::VectorXd(), x);
        fd.evaluations = 0;
        double f = 0;
        nlopt_optimize(fd_opt, x.data(), &f);
        x = x.cwiseMax(retargeting.lower_limits()).cwiseMin(retargeting.upper_limits());
        evaluations += fd.evaluations;
      }
      times.Add(std::chrono::steady_clock::now() - start);
      residual += analytic ? retargeting.last_report().objective
                           : optimizer.Evaluate({x.data(), static_cast<std::size_t>(x.size())}, {});
    }
  }
  state.counters["evals_per_frame"] = benchmark::Counter(evaluations, benchmark::Counter::kAvgIterations);
  state.counters["mean_f"] = benchmark::Counter(residual, benchmark::Counter::kAvgIterations);
  nlopt_destroy(fd_opt);
}
BENCHMARK(BM_DexSolve)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace tb::retarget
