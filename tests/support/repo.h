#pragma once

// The repository's own files for tests and benchmarks: paths are taken from the source tree (TB_SOURCE_DIR), so a
// test passes from any working directory.

#include <string>
#include <string_view>

namespace tb::testing {

/// `path` (relative to the repository root) as an absolute path into the source tree.
inline std::string Repo(std::string_view path) { return std::string(TB_SOURCE_DIR) + "/" + std::string(path); }

inline constexpr std::string_view kSo101Scene = "scenes/so101_follower.xml";
inline constexpr std::string_view kPandaScene = "scenes/panda_follower.xml";
inline constexpr std::string_view kSo101JointPipeline = "scenes/pipelines/so101_follower_joint.yaml";
inline constexpr std::string_view kSo101TaskPipeline = "scenes/pipelines/so101_follower_task.yaml";

}  // namespace tb::testing
