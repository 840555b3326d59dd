#pragma once

// The LEAP Hand fixtures of the dex-retargeting tests: the shipped files (scenes/hands/leap_hand/), the check
// configurations C0-C4 and dex-retargeting's dof order. The configurations and their expected values were computed
// independently of this code (a numpy forward kinematics from the URDF XML, and dex-retargeting's own optimiser code
// run on it); the tables are in the tests that use them.

#include <array>
#include <utility>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "retarget/dexhand/hand_kinematics.h"

namespace tb::dex::testing {

inline std::string LeapFile(std::string_view name) {
  return std::string(TB_SOURCE_DIR) + "/scenes/hands/leap_hand/" + std::string(name);
}

/// dex-retargeting's (pinocchio's) dof order of the LEAP Hand, by joint name.
inline const std::vector<std::string>& LeapDofOrder() {
  static const std::vector<std::string> order = {"1",  "0",  "2",  "3", "12", "13", "14", "15",
                                                 "5",  "4",  "6",  "7", "9",  "8",  "10", "11"};
  return order;
}

inline constexpr std::size_t kLeapDofs = 16;
using ByJointName = std::array<double, kLeapDofs>;  // q of joints "0", "1", ..., "15"

/// C0: zero.
inline constexpr ByJointName kC0 = {};
/// C1: the right hand's limit midpoints, dex-retargeting's first warm start.
inline constexpr ByJointName kC1 = {0,     0.958, 0.6895, 0.838, 0,      0.958,  0.6895, 0.838,
                                    0,     0.958, 0.6895, 0.838, 0.8725, 0.9865, 0.35,   0.27};
/// C2: a grasp.
inline constexpr ByJointName kC2 = {0, 1.2, 1.0, 0.8, 0, 1.2, 1.0, 0.8, 0, 1.2, 1.0, 0.8, 1.0, 0.6, 0.4, 0.6};
/// C3: 0.1 + 0.05 k, every joint different (catches order mix-ups).
inline constexpr ByJointName kC3 = {0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45,
                                    0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85};
/// C4: every joint of the right hand at its lower limit.
inline constexpr ByJointName kC4 = {-1.047, -0.314, -0.506, -0.366, -1.047, -0.314, -0.506, -0.366,
                                    -1.047, -0.314, -0.506, -0.366, -0.349, -0.47,  -1.20,  -1.34};

/// `q` (by joint name) in the dof order of `hand`.
inline Eigen::VectorXd InDofOrder(const HandKinematics& hand, const ByJointName& q) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(hand.num_dofs()));
  for (std::size_t d = 0; d < hand.num_dofs(); ++d) {
    out[static_cast<Eigen::Index>(d)] = q[static_cast<std::size_t>(std::stoi(hand.dof_names()[d]))];
  }
  return out;
}

/// Rows of a list of 3-vectors.
inline Eigen::Matrix<double, Eigen::Dynamic, 3> Rows(const std::vector<Eigen::Vector3d>& rows) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> out(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return out;
}

/// The right hand's URDF text with mimic tags added: joint 3 follows 2, 7 follows 6, 11 follows 10, each as
/// q = 0.8 q_source + 0.05.
inline std::string LeapRightWithMimics() {
  std::string urdf = ReadRegularFile(LeapFile("leap_hand_right.urdf"), kMaxConfigFileBytes, "test", "URDF");
  for (const auto& [joint, source] : {std::pair{"3", "2"}, std::pair{"7", "6"}, std::pair{"11", "10"}}) {
    const std::string open = std::string("<joint name=\"") + joint + "\" type=\"revolute\">";
    const std::size_t at = urdf.find(open);
    TB_DEMAND(at != std::string::npos);
    urdf.insert(at + open.size(), std::string("<mimic joint=\"") + source + "\" multiplier=\"0.8\" offset=\"0.05\"/>");
  }
  return urdf;
}

inline HandKinematics LeapRightWithMimicsKinematics() {
  return HandKinematics(
      kin::Model::FromUrdfString(LeapRightWithMimics(), "leap_mimic.urdf", kin::UrdfOptions{.allow_mimic_joints = true}));
}

}  // namespace tb::dex::testing
