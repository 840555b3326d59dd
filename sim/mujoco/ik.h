#pragma once

// Damped-least-squares differential inverse kinematics on a MuJoCo site (mj_jacSite), run on a scratch mjData so
// the simulated state is never disturbed, with every buffer allocated at construction.
//
// Each iteration computes the site pose at q, the error e = [p_WT - p_WS; w] (w: the rotation vector taking the
// site's orientation to the target's, world frame), the weighted Jacobian Jw = W J (W = diag(wp I3, wr I3)), and
// the step dq = Jwᵀ (Jw Jwᵀ + λ² I6)⁻¹ W e, limited to max_step_rad per joint, then clamps q to the joint limits.
//
// Poses are tb::Pose, [x, y, z, qx, qy, qz, qw] (metres; unit quaternion, scalar last), the layout of the ee_pose
// action.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "retarget/core/pose.h"
#include "sim/mujoco/model.h"

namespace tb::sim {

/// [x, y, z, qx, qy, qz, qw]: metres, unit quaternion with the scalar last.

struct IkConfig {
  /// The end-effector site.
  std::string site{"ee"};
  /// Joints the solver may move, in the order of its q vector. Empty: every joint with a position actuator that
  /// moves the site (the arm; not the gripper jaw), in qpos order.
  std::vector<std::string> joints;
  /// λ of the damped least squares, in weighted-error units (m·wp); larger is more robust near singularities but
  /// converges more slowly.
  double damping{1e-3};
  int max_iterations{100};
  /// Weight wp of the position error, 1/m, and wr of the orientation error, 1/rad. wr = 0: position only.
  double position_weight{1.0};
  double orientation_weight{0.3};
  /// Converged when both residuals are at most these.
  double position_tolerance_m{1e-5};
  double orientation_tolerance_rad{1e-4};
  /// Largest change of one joint in one iteration, rad or m.
  double max_step_rad{0.25};
};

enum class IkStatus {
  kConverged,     ///< both residuals within tolerance
  kNotConverged,  ///< max_iterations reached: the target is unreachable (or beyond the limits) from this seed
  kInvalidTarget  ///< the target held a NaN or infinity, or a zero quaternion; q untouched
};

/// The outcome of one solve: what the IK residual is after the last iteration.
struct IkResult {
  IkStatus status = IkStatus::kInvalidTarget;
  int iterations = 0;
  double position_error_m = 0.0;       ///< |p_WT - p_WS|
  double orientation_error_rad = 0.0;  ///< geodesic angle between the target and site orientations, [0, π]
};

/// A DLS IK solver for one site of one model. Keeps a pointer to the model: the Model must outlive it.
class DifferentialIk {
 public:
  /// Resolves the site and joints and allocates the scratch data and Jacobians.
  /// @throws std::exception naming the model if the site is missing (listing the sites), a configured joint is
  ///         not a hinge or slide joint, or no joint moves the site; or if a weight, damping or tolerance is
  ///         negative or max_iterations < 1.
  DifferentialIk(const Model& model, IkConfig config);
  DifferentialIk(DifferentialIk&&) noexcept;
  DifferentialIk& operator=(DifferentialIk&&) noexcept;
  ~DifferentialIk();

  const IkConfig& config() const { return config_; }
  /// The solver's joints, in the order of q.
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  std::size_t num_joints() const { return joint_names_.size(); }
  /// Joint limits in q order (-inf/+inf for unlimited joints), rad or m.
  const std::vector<double>& lower_limits() const { return lower_; }
  const std::vector<double>& upper_limits() const { return upper_; }
  /// Each solver joint's address in qpos.
  const std::vector<QposAddress>& qpos_addresses() const { return qpos_address_; }

  /// Copies the whole configuration (qpos) of `data` into the scratch state, so joints the solver does not move
  /// (the gripper, free objects) sit where they are in the simulation. Does not allocate.
  void SetBackground(const Data& data);

  /// Solves for the site to reach X_WT, starting from and writing to q (num_joints() x 1). Does not allocate.
  /// @throws std::exception if q.size() != num_joints().
  IkResult Solve(const Pose& X_WT, std::span<double> q);

  /// The site pose X_WS at joint positions q (others from the background), for tests and reports.
  Pose SitePose(std::span<const double> q);

 private:
  struct Workspace;

  void Kinematics(std::span<const double> q);

  std::uint64_t model_id_;
  const mjModel_* model_;  // not owned: the Model must outlive the solver
  IkConfig config_;
  int site_id_ = -1;
  std::vector<std::string> joint_names_;
  std::vector<QposAddress> qpos_address_;
  std::vector<DofAddress> dof_address_;
  std::vector<double> lower_;
  std::vector<double> upper_;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace tb::sim
