#pragma once

// The dex-retargeting YAML configuration (dexsuite/dex-retargeting@3f56141b, v0.5.0:
// src/dex_retargeting/retargeting_config.py, class RetargetingConfig), read as upstream reads it: every key, its
// default, the same per-type requirements. The file's top-level key is `retargeting:`; the keys under it are
//
//   key                          default   used by            meaning
//   type                         required  all                vector | position | dexpilot (any case: DexPilot)
//   urdf_path                    required  all                the robot hand's URDF
//   add_dummy_free_joint         false     all                prepend a 6-DoF free joint (x, y, z, then rotations)
//   target_joint_names           null      all                the optimised joints, in order; null = every dof
//   target_link_human_indices    null      vector, position   vector: [[origin...], [task...]]; position: [i...]
//   wrist_link_name              null      DexPilot           origin of the wrist vectors (required)
//   finger_tip_link_names        null      DexPilot           2 to 5 links, the thumb first (required)
//   target_link_names            null      position           the links matched to the human keypoints (required)
//   target_origin_link_names     null      vector             origin link of each vector (required)
//   target_task_link_names       null      vector             task link of each vector (required, same length)
//   scaling_factor               1.0       vector, DexPilot   robot / human hand size
//   normal_delta                 4e-3      vector, position   weight of the pull toward the previous solution
//   huber_delta                  0.02      vector, position   smooth-L1 beta (DexPilot always uses 0.03)
//   project_dist                 0.03      DexPilot           pinch enter distance (m)
//   escape_dist                  0.05      DexPilot           pinch exit distance (m)
//   has_joint_limits             true      all                bound the solution by the URDF limits (+-1e-3)
//   ignore_mimic_joint           false     all                do not couple mimic joints
//   low_pass_alpha               0.1       all                output filter; outside [0, 1] = no filter
//
// Deviations from upstream, on purpose (README, "Deliberate deviations"):
//   - a relative urdf_path is taken relative to the YAML file's folder (upstream: a process-wide default folder, the
//     working directory unless set_default_urdf_dir() was called), so a config and its URDF move together;
//   - an unknown key, a missing required key and a wrong type are errors naming the file, the line and the key
//     (upstream raises a TypeError or, for some missing keys, an AttributeError from its own check);
//   - a human index outside MediaPipe's 0..20 is refused here (upstream fails on every frame instead);
//   - null is accepted only for the keys whose default is null (upstream would store None and fail later);
//   - scalars follow YAML 1.1 as PyYAML reads them where it matters: true/false/yes/no/on/off in their three cases.
// The checks that need the URDF (link and joint names, mimic rules) are made when the optimiser is built.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tb::dex {

/// The three optimisers of dex-retargeting.
enum class RetargetingType { kVector, kPosition, kDexPilot };

/// "vector", "position" or "DexPilot".
std::string_view ToString(RetargetingType type);

/// MediaPipe's 21 hand keypoints: the indices target_link_human_indices refers to.
inline constexpr int kNumHumanKeypoints = 21;

/// dex-retargeting's RetargetingConfig, with upstream's defaults.
struct RetargetingConfig {
  std::string source;  ///< the YAML file it came from ("" when built in code), for messages
  RetargetingType type = RetargetingType::kVector;
  std::string urdf_path;  ///< resolved: absolute, or relative to the working directory
  bool add_dummy_free_joint = false;
  std::optional<std::vector<std::string>> target_joint_names;
  /// vector: two rows (origin, task) of N indices; position: one row of N indices; DexPilot: unused.
  std::optional<std::vector<std::vector<int>>> target_link_human_indices;
  std::optional<std::string> wrist_link_name;
  std::optional<std::vector<std::string>> finger_tip_link_names;
  std::optional<std::vector<std::string>> target_link_names;
  std::optional<std::vector<std::string>> target_origin_link_names;
  std::optional<std::vector<std::string>> target_task_link_names;
  double scaling_factor = 1.0;
  double normal_delta = 4e-3;
  double huber_delta = 0.02;
  double project_dist = 0.03;
  double escape_dist = 0.05;
  bool has_joint_limits = true;
  bool ignore_mimic_joint = false;
  double low_pass_alpha = 0.1;
};

/// Reads a dex-retargeting YAML file. A relative urdf_path is resolved against the file's folder.
/// @throws std::exception "<file>:<line>: ..." naming the key for an unreadable file, a YAML syntax error, a missing
///         `retargeting:` mapping, an unknown, missing, repeated or mistyped key, or a check of Validate failing.
RetargetingConfig LoadRetargetingConfig(const std::string& path);

/// The same for YAML text; `source` names it in messages and `base_dir` is where a relative urdf_path starts.
RetargetingConfig ParseRetargetingConfig(std::string_view yaml, const std::string& source,
                                         const std::string& base_dir);

/// Upstream's per-type checks (RetargetingConfig.__post_init__) plus ours, for a config built in code:
/// vector needs origin and task link lists of one length and a 2 x N index array; position needs target_link_names
/// and N indices; DexPilot needs wrist_link_name and 2 to 5 finger_tip_link_names; indices are in 0..20; numbers
/// are finite and huber_delta is not negative (torch's SmoothL1Loss refuses a negative beta).
/// @throws std::exception starting with `where` and naming the key.
void Validate(const RetargetingConfig& config, std::string_view where);

}  // namespace tb::dex
