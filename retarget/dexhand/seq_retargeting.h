#pragma once

// dex-retargeting's SeqRetargeting and LPFilter (dexsuite/dex-retargeting@3f56141b: seq_retarget.py,
// optimizer_utils.py): one optimiser run frame after frame.
//
// Retarget(reference), per frame:
//   1. x0 = the previous raw solution clipped to the target joints' URDF limits (first frame: their midpoints; 0
//      without limits);
//   2. SLSQP from x0 within limits +- 1e-3 (none with has_joint_limits: false), the objective's regulariser anchored
//      at x0 (optimizer.h);
//   3. the solution, rounded to float32 as upstream returns it, is the next frame's warm start;
//   4. the full dof vector (zeros, fixed values, solution, mimic joints) goes through the low-pass filter:
//      y_1 = q_1, then y_k = y_(k-1) + alpha (q_k - y_(k-1)). The filter acts on the output only; the warm start is
//      the unfiltered solution. Outputs are not clipped, so they may pass a URDF limit by up to 1e-3.
// NLopt's outcomes, as upstream: a generic FAILURE returns the clipped warm start as the solution (and it becomes the
// next warm start); any other negative result (ROUNDOFF_LIMITED, FORCED_STOP, INVALID_ARGS, OUT_OF_MEMORY) fails
// the frame: Retarget returns false and nothing changes (Isaac Teleop then commands zeros).
// Reset() puts the warm start back at the midpoints; as upstream it leaves the filter and DexPilot's pinch state
// alone.
//
// low_pass_alpha outside [0, 1] means no filter upstream; here it is alpha = 1 (y = q exactly), the same output, so
// that alpha can be tuned live within [0, 1]. Nothing here allocates per frame outside NLopt.

#include <cstddef>
#include <memory>

#include <Eigen/Core>

#include "retarget/dexhand/optimizer.h"
#include "retarget/dexhand/retargeting_config.h"

namespace tb::dex {

/// dex-retargeting's LPFilter on a fixed-size vector.
class LowPassFilter {
 public:
  /// @param alpha weight of the new sample, in [0, 1] (1: pass-through, 0: frozen at the first sample)
  LowPassFilter(std::size_t size, double alpha);

  double alpha() const { return alpha_; }
  /// @throws std::exception unless 0 <= alpha <= 1.
  void set_alpha(double alpha);
  bool initialised() const { return initialised_; }
  /// The next output for sample `x`. Does not allocate.
  const Eigen::VectorXd& Next(const Eigen::Ref<const Eigen::VectorXd>& x);
  /// Forgets the state: the next sample passes unchanged.
  void Reset() { initialised_ = false; }

 private:
  double alpha_;
  bool initialised_ = false;
  Eigen::VectorXd y_;
};

/// The filter alpha upstream's `low_pass_alpha` means: itself within [0, 1], 1 (no filter) outside.
double EffectiveLowPassAlpha(double low_pass_alpha);

class SeqRetargeting {
 public:
  /// Uses config.has_joint_limits and config.low_pass_alpha; `optimizer` must have been built from `config`.
  SeqRetargeting(std::unique_ptr<Optimizer> optimizer, const RetargetingConfig& config);

  /// Loads the URDF (config.urdf_path, or `urdf_override` when not empty, as Isaac Teleop's hand_urdf) and builds
  /// the optimiser config.type names (upstream's RetargetingConfig.build()).
  /// @throws std::exception naming the file, key, link or joint for anything the config or URDF gets wrong.
  static SeqRetargeting Build(const RetargetingConfig& config, const std::string& urdf_override = {});

  Optimizer& optimizer() { return *optimizer_; }
  const Optimizer& optimizer() const { return *optimizer_; }
  const HandKinematics& kinematics() const { return optimizer_->kinematics(); }
  std::size_t num_dofs() const { return kinematics().num_dofs(); }

  /// One frame (see the file comment): `reference` is num_reference_rows() x 3 and `fixed` the fixed dofs' values
  /// (empty when there are none). Returns false when the frame failed (output() is then unchanged). Does not
  /// allocate outside NLopt. @throws std::exception if a size does not match the optimiser (upstream's ValueError).
  bool Retarget(const Eigen::Ref<const ReferenceRows>& reference,
                const Eigen::Ref<const Eigen::VectorXd>& fixed = Eigen::VectorXd());
  /// The last filtered full dof vector (dof order).
  const Eigen::VectorXd& output() const { return output_; }
  /// The last raw solution (the next warm start before clipping), in target order.
  const Eigen::VectorXd& last_qpos() const { return last_qpos_; }
  /// The x0 the last Retarget started from (the clipped warm start), in target order.
  const Eigen::VectorXd& warm_start() const { return warm_start_; }
  /// Sets the warm start from a full dof vector (upstream's set_qpos).
  void SetQpos(const Eigen::Ref<const Eigen::VectorXd>& full);
  const SolveReport& last_report() const { return report_; }
  /// Frames retargeted since construction or Reset().
  std::size_t num_retargeting() const { return num_retargeting_; }

  /// Warm start back to the limit midpoints; the filter and DexPilot's pinch state are kept (upstream's reset()).
  void Reset();

  LowPassFilter& filter() { return filter_; }
  const LowPassFilter& filter() const { return filter_; }
  /// Lower and upper limits of the target joints (without the 1e-3 margin).
  const Eigen::VectorXd& lower_limits() const { return lower_; }
  const Eigen::VectorXd& upper_limits() const { return upper_; }

 private:
  std::unique_ptr<Optimizer> optimizer_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Eigen::VectorXd last_qpos_;
  Eigen::VectorXd warm_start_;
  Eigen::VectorXd x_;
  Eigen::VectorXd full_;
  Eigen::VectorXd output_;
  LowPassFilter filter_;
  SolveReport report_;
  std::size_t num_retargeting_ = 0;
};

/// The bound margin upstream's SeqRetargeting adds to the URDF limits (rad or m).
inline constexpr double kJointLimitMargin = 1e-3;
/// Upstream's placeholder limits for has_joint_limits: false.
inline constexpr double kNoJointLimit = 1e4;

}  // namespace tb::dex
