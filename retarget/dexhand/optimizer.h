#pragma once

// dex-retargeting's three optimisers (dexsuite/dex-retargeting@3f56141b: src/dex_retargeting/optimizer.py) on our
// kinematics, with analytic gradients and NLopt's LD_SLSQP, as upstream.
//
// Variables x: the target joints (config target_joint_names; every non-mimic dof when none is given), in that
// order. The full configuration for kinematics is q = 0, q[fixed] = the fixed values, q[target] = x, then each mimic
// joint q[m] = multiplier * q[source] + offset. With f a function of the task-link positions p_l (root frame),
//
//   grad f(x) = sum_l J_l^T df/dp_l + 2 lambda (x - x_prev),
//
// where J_l = dp_l/dq restricted to the target columns, with the chain rule for mimic joints (column of the source
// += multiplier * column of the mimic). As upstream, the regulariser is in the gradient only, never in f: SLSQP
// sees a gradient that is not f's, which acts as a soft pull toward the previous frame (x_prev, the warm start).
//
// rho_beta is torch's SmoothL1Loss(beta), not the textbook Huber function: rho(u) = u^2 / (2 beta) for |u| < beta,
// |u| - beta / 2 otherwise (Huber with delta = beta is beta * rho).
//
//   type      reference rows                      f(x)                                        beta    ftol_abs
//   position  N target positions Y_l              mean over 3N coordinates of rho(p_lc - Y_lc)  huber_delta  1e-5
//   vector    N human vectors v_i                 mean over i of rho(|p_task - p_origin - s v_i|)  huber_delta 1e-6
//   DexPilot  M = P + n human vectors (below)     sum_k w_k rho(|p_task - p_origin - ref_k|) / M   0.03  1e-6
//
// DexPilot (n fingertips F_1..F_n, the thumb first, wrist W; P = n(n-1)/2 finger pairs): vectors are, in order, the
// pairs i < j with origin F_j and task F_i (the first n - 1 are the thumb pairs), then W -> F_i. Its pinch state,
// updated once per frame from the unscaled human pair lengths d_k and kept across frames: a thumb pair is projected
// from d_k < project_dist until d_k > escape_dist; another pair (a, b) is projected when both (thumb, a) and
// (thumb, b) are and d_k <= 0.03 (a literal). A projected pair's reference is v_k / (d_k + 1e-6) times 1e-4 m (thumb
// pairs) or 0.03 m (other pairs), not scaled; its weight is 200 (thumb) or 400 (other), else 1; each wrist vector
// weighs P + n. DexPilot's beta (0.03) and lambda (4e-3) are constants upstream: the config's huber_delta and
// normal_delta do not reach it.
//
// Stopping: only ftol_abs (upstream's), plus, as a deviation, a cap of kMaxEvaluations objective evaluations so that
// one frame's latency is bounded (upstream has none; a warm-started frame takes 20-50, a cold start about 70).
//
// After construction nothing here allocates, except inside NLopt's nlopt_optimize (its SLSQP work arrays; see the
// README's figures). An optimiser is tied to its address (NLopt holds a pointer to it): not copyable or movable.

#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "retarget/dexhand/hand_kinematics.h"
#include "retarget/dexhand/retargeting_config.h"

namespace tb::dex {

/// torch's SmoothL1Loss for one element: see the file comment.
inline double SmoothL1(double u, double beta) {
  const double a = u < 0 ? -u : u;
  return a < beta ? 0.5 * u * u / beta : a - 0.5 * beta;
}
/// Its derivative (torch's backward): u / beta inside, sign(u) outside (0 at u = 0).
inline double SmoothL1Derivative(double u, double beta) {
  if (u < 0 ? -u < beta : u < beta) return u / beta;
  return u > 0 ? 1.0 : (u < 0 ? -1.0 : 0.0);
}

/// DexPilot's constants (DexPilotOptimizer's constructor defaults; not settable from the YAML).
inline constexpr double kDexPilotHuberDelta = 0.03;
inline constexpr double kDexPilotNormalDelta = 4e-3;
inline constexpr double kDexPilotThumbPinchLength = 1e-4;   ///< eta1, m
inline constexpr double kDexPilotFingerApartLength = 0.03;  ///< eta2, m
inline constexpr double kDexPilotOtherPairGate = 0.03;      ///< m; a literal upstream, not project_dist
inline constexpr double kDexPilotThumbPairWeight = 200.0;
inline constexpr double kDexPilotOtherPairWeight = 400.0;
/// upstream's ftol_abs
inline constexpr double kPositionFtolAbs = 1e-5;
inline constexpr double kVectorFtolAbs = 1e-6;
/// Our cap on objective evaluations per frame (not upstream's; see the file comment).
inline constexpr int kMaxEvaluations = 1000;

/// How one Solve ended.
struct SolveReport {
  int nlopt_result = 0;  ///< NLopt's nlopt_result: 1..6 success (3 = FTOL_REACHED, 5 = MAXEVAL_REACHED), < 0 failure
  int evaluations = 0;   ///< objective evaluations
  double objective = 0;  ///< f at the returned point (without the regulariser)
  bool succeeded() const { return nlopt_result > 0; }
};

/// NLopt's name of a result code ("FTOL_REACHED", "FAILURE", ...).
std::string_view NloptResultName(int nlopt_result);

/// Reference rows: N x 3, one per vector (vector, DexPilot) or target link (position).
using ReferenceRows = Eigen::Matrix<double, Eigen::Dynamic, 3>;

class Optimizer {
 public:
  virtual ~Optimizer();
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;

  RetargetingType type() const { return type_; }
  const HandKinematics& kinematics() const { return kinematics_; }
  /// The optimisation variables, in order.
  const std::vector<std::string>& target_joint_names() const { return target_names_; }
  /// The dof index of each variable.
  const std::vector<std::size_t>& target_dofs() const { return target_dofs_; }
  /// The dofs that are neither variables nor (with the adaptor) mimic joints: the fixed values, in dof order.
  const std::vector<std::size_t>& fixed_dofs() const { return fixed_dofs_; }
  /// The mimic joints the adaptor applies (empty with ignore_mimic_joint), with the source as a variable index.
  struct Mimic {
    std::size_t dof = 0;
    std::size_t source_target = 0;
    double multiplier = 1.0;
    double offset = 0.0;
  };
  const std::vector<Mimic>& mimic_joints() const { return mimic_; }
  std::size_t num_targets() const { return target_dofs_.size(); }

  /// Rows of the reference and the human keypoints (MediaPipe indices) each row is made from: vector and DexPilot
  /// rows are keypoint[task] - keypoint[origin]; position rows are keypoint[task] (origin unused).
  std::size_t num_reference_rows() const { return human_task_.size(); }
  const std::vector<int>& human_origin_indices() const { return human_origin_; }
  const std::vector<int>& human_task_indices() const { return human_task_; }

  double huber_delta() const { return huber_delta_; }
  double normal_delta() const { return normal_delta_; }
  double ftol_abs() const { return ftol_abs_; }
  /// vector and DexPilot; 1 for position (unused). Live-tunable.
  double scaling_factor() const { return scaling_; }
  void set_scaling_factor(double scaling) { scaling_ = scaling; }

  /// Bounds on the variables (upstream's SeqRetargeting sets URDF limits +- 1e-3); none until set.
  void SetBounds(const Eigen::Ref<const Eigen::VectorXd>& lower, const Eigen::Ref<const Eigen::VectorXd>& upper);

  /// Prepares the objective for `reference` (num_reference_rows() x 3), the fixed dofs' values (fixed_dofs() order)
  /// and x_prev (the regulariser's anchor, rounded to float32 as upstream). DexPilot updates its pinch state here,
  /// once per call. Does not allocate.
  /// @throws std::exception if a size does not match this optimiser.
  void SetReference(const Eigen::Ref<const ReferenceRows>& reference, const Eigen::Ref<const Eigen::VectorXd>& fixed,
                    const Eigen::Ref<const Eigen::VectorXd>& x_prev);

  /// upstream's objective closure at `x`: returns f and, when `grad` is not empty, writes the gradient (regulariser
  /// included). Does not allocate. @pre SetReference was called.
  double Evaluate(std::span<const double> x, std::span<double> grad);

  /// One frame: SetReference with x_prev = x, then SLSQP from x, which receives the solution. Does not allocate
  /// outside NLopt.
  SolveReport Solve(const Eigen::Ref<const ReferenceRows>& reference, const Eigen::Ref<const Eigen::VectorXd>& fixed,
                    Eigen::Ref<Eigen::VectorXd> x);

  /// Forgets state kept across frames (DexPilot's pinch state); upstream never does, teleopbench's reset pulse does.
  virtual void ResetState() {}

  /// The full dof vector for `x`: zeros, the fixed values, x, then the mimic joints. Does not allocate.
  void FullConfiguration(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& fixed,
                         Eigen::Ref<Eigen::VectorXd> q) const;

 protected:
  /// Validates `config` and resolves the variables, fixed dofs and mimic adaptor (upstream's Optimizer.__init__ and
  /// set_kinematic_adaptor). @throws std::exception starting with `where` for an invalid config, an unknown joint,
  /// a mimic rule broken, or add_dummy_free_joint without the dummy joints in `kinematics`.
  Optimizer(RetargetingType type, HandKinematics kinematics, const RetargetingConfig& config, std::string_view where,
            double huber_delta, double normal_delta, double ftol_abs);

  /// Declares the links the loss reads (after the constructor resolved them); returns each one's row in positions.
  std::size_t AddLink(kin::LinkIndex link);
  void SetHumanIndices(std::vector<int> origin, std::vector<int> task);

  /// Called by SetReference with the reference rows: store what the loss needs. No allocation.
  virtual void PrepareReference(const Eigen::Ref<const ReferenceRows>& reference) = 0;
  /// f from the link positions (rows in AddLink order) and, when `dfdp` is not null, df/dp (same layout).
  virtual double Loss(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& positions,
                      Eigen::Matrix<double, Eigen::Dynamic, 3>* dfdp) const = 0;

  const HandKinematics& hand() const { return kinematics_; }

 private:
  static double NloptObjective(unsigned n, const double* x, double* grad, void* data) noexcept;

  RetargetingType type_;
  HandKinematics kinematics_;
  std::vector<std::string> target_names_;
  std::vector<std::size_t> target_dofs_;
  std::vector<std::size_t> fixed_dofs_;
  std::vector<Mimic> mimic_;
  std::vector<int> human_origin_;
  std::vector<int> human_task_;
  double huber_delta_;
  double normal_delta_;
  double ftol_abs_;
  double scaling_ = 1.0;

  std::vector<kin::LinkIndex> links_;
  // Per-frame state and scratch, sized at construction.
  Eigen::VectorXd q_;        // full configuration, dof order
  Eigen::VectorXd x_prev_;   // float32-rounded anchor of the regulariser
  Eigen::VectorXd fixed_;    // float32-rounded values of the fixed dofs
  ReferenceRows reference_;  // float32-rounded reference rows
  Eigen::VectorXd grad_q_;   // df/dq over all dofs
  Eigen::Matrix<double, Eigen::Dynamic, 3> positions_;
  Eigen::Matrix<double, Eigen::Dynamic, 3> dfdp_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian_;
  int evaluations_ = 0;
  struct NloptHandle;
  std::unique_ptr<NloptHandle> nlopt_;
};

/// type vector: N (origin, task) link pairs.
class VectorOptimizer final : public Optimizer {
 public:
  VectorOptimizer(HandKinematics kinematics, const RetargetingConfig& config);
  /// The scaled reference of the last SetReference (N x 3, float32-rounded as upstream's tensor).
  const ReferenceRows& target_vectors() const { return target_; }

 private:
  void PrepareReference(const Eigen::Ref<const ReferenceRows>& reference) override;
  double Loss(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& positions,
              Eigen::Matrix<double, Eigen::Dynamic, 3>* dfdp) const override;

  std::vector<std::size_t> origin_rows_;  // into the link positions
  std::vector<std::size_t> task_rows_;
  ReferenceRows target_;
};

/// type position: N target links.
class PositionOptimizer final : public Optimizer {
 public:
  PositionOptimizer(HandKinematics kinematics, const RetargetingConfig& config);

 private:
  void PrepareReference(const Eigen::Ref<const ReferenceRows>& reference) override;
  double Loss(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& positions,
              Eigen::Matrix<double, Eigen::Dynamic, 3>* dfdp) const override;

  std::vector<std::size_t> rows_;
  ReferenceRows target_;
};

/// type DexPilot: the fingertip-pair and wrist vectors with the pinch state (see the file comment).
class DexPilotOptimizer final : public Optimizer {
 public:
  DexPilotOptimizer(HandKinematics kinematics, const RetargetingConfig& config);

  std::size_t num_fingers() const { return num_fingers_; }
  /// P = n(n - 1) / 2 finger pairs; the M = P + n vectors are the pairs, then the wrist vectors.
  std::size_t num_pairs() const { return num_pairs_; }
  /// The pinch state of each pair (thumb pairs first) after the last SetReference; all false before the first.
  const std::vector<bool>& projected() const { return projected_; }
  /// Each vector's weight and reference (float32-rounded) after the last SetReference.
  const Eigen::VectorXd& weights() const { return weights_; }
  const ReferenceRows& reference_vectors() const { return target_; }
  double project_dist() const { return project_dist_; }
  double escape_dist() const { return escape_dist_; }
  /// Every pair back to not projected.
  void ResetState() override { std::fill(projected_.begin(), projected_.end(), false); }

 private:
  void PrepareReference(const Eigen::Ref<const ReferenceRows>& reference) override;
  double Loss(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& positions,
              Eigen::Matrix<double, Eigen::Dynamic, 3>* dfdp) const override;

  std::size_t num_fingers_ = 0;
  std::size_t num_pairs_ = 0;
  double project_dist_;
  double escape_dist_;
  std::vector<std::size_t> origin_rows_;
  std::vector<std::size_t> task_rows_;
  std::vector<bool> projected_;
  Eigen::VectorXd weights_;
  ReferenceRows target_;
};

/// Builds the optimiser `config.type` describes on `kinematics`.
/// @throws std::exception naming config.source and the key for a link or joint the URDF does not have, a mimic rule
///         broken, or (DexPilot) a finger count outside 2..5.
std::unique_ptr<Optimizer> MakeOptimizer(const RetargetingConfig& config, HandKinematics kinematics);

}  // namespace tb::dex
