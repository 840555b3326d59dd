#pragma once

// A leader frame as an SO-101 device delivers it, for tests and benchmarks of the per-frame path.

#include <string>
#include <vector>

#include "retarget/core/joint_state.h"
#include "retarget/nodes/so101_pipelines.h"

namespace tb::testing {

/// Fills `frame` with the six SO-101 joints at positions phase + 0.1·i, reusing its storage.
inline void FillSo101Frame(JointStateFrame& frame, double phase) {
  const std::vector<std::string>& names = retarget::So101JointNames();
  frame.device_id = "so101_leader";
  frame.joints.resize(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    frame.joints[i].name = names[i];
    frame.joints[i].position = phase + 0.1 * static_cast<double>(i);
  }
}

}  // namespace tb::testing
