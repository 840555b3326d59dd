#include "retarget/nodes/joint_state_source.h"

#include <cmath>
#include <string_view>
#include <unordered_set>
#include <utility>

#include "retarget/core/error.h"

namespace tb::retarget {

std::string_view JointStateSourceStatusName(JointStateSource::Status status) {
  switch (status) {
    case JointStateSource::Status::kOk: return "ok";
    case JointStateSource::Status::kNoFrame: return "no_frame";
    case JointStateSource::Status::kMissingJoint: return "missing_joint";
    case JointStateSource::Status::kInvalidJoint: return "invalid_joint";
  }
  return "unknown";
}

JointStateSource::JointStateSource(std::string name, JointStateSourceConfig config)
    : Node(std::move(name)), config_(std::move(config)), wire_index_hint_(config_.joint_names.size(), 0) {
  TB_THROW_UNLESS(!config_.joint_names.empty(), "JointStateSource(): node '", this->name(),
                  "': joint_names is empty; list the device joints to emit");
  TB_THROW_UNLESS(config_.joint_names.size() <= kMaxJointsPerFrame, "JointStateSource(): node '", this->name(),
                  "': joint_names lists ", config_.joint_names.size(), " joints; a frame holds at most ",
                  kMaxJointsPerFrame);
  std::unordered_set<std::string_view> seen;
  for (const std::string& joint : config_.joint_names) {
    TB_THROW_UNLESS(seen.insert(joint).second, "JointStateSource(): node '", this->name(), "': joint '", joint,
                    "' is listed twice in joint_names");
  }
  AddInput(std::string(kDeviceInput),
           GroupType("deviceio_joint_state_output", {SlotType::JointStateFrame("joint_state")}), /*optional=*/true);
  AddOutput(std::string(kJointsOutput), GroupType::NamedScalars("joints", config_.joint_names), /*optional=*/true);
}

void JointStateSource::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& /*context*/) {
  const GroupBuffer& device = inputs[0];
  GroupBuffer& joints = outputs[0];
  if (!device.present()) {
    last_status_ = Status::kNoFrame;
    return;  // outputs start absent every frame
  }
  const JointStateFrame& frame = device.joint_state(0);
  // Devices send the same joints in the same order every frame, so each joint is first looked for where it was
  // last time. That shortcut is only taken when the frame holds exactly the configured joints: then, if every one
  // is found, each sits at its own index and no name can be duplicated, so "the last occurrence wins" still holds.
  const bool same_size = frame.joints.size() == config_.joint_names.size();
  for (std::size_t j = 0; j < config_.joint_names.size(); ++j) {
    const std::string& name = config_.joint_names[j];
    const JointSample* sample = nullptr;
    if (same_size && wire_index_hint_[j] < frame.joints.size() && frame.joints[wire_index_hint_[j]].name == name) {
      sample = &frame.joints[wire_index_hint_[j]];
    } else if ((sample = frame.Find(name)) != nullptr) {
      wire_index_hint_[j] = static_cast<std::size_t>(sample - frame.joints.data());
    }
    if (sample == nullptr) {
      last_status_ = Status::kMissingJoint;
      last_bad_joint_ = j;
      ++missing_joint_frames_;
      joints.set_absent();
      return;
    }
    if (!sample->valid || !std::isfinite(sample->position)) {
      last_status_ = Status::kInvalidJoint;
      last_bad_joint_ = j;
      ++invalid_joint_frames_;
      joints.set_absent();
      return;
    }
    joints.set_float(j, sample->position);
  }
  last_status_ = Status::kOk;
}

}  // namespace tb::retarget
