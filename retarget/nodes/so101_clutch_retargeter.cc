#include "retarget/nodes/so101_clutch_retargeter.h"

#include <cmath>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/rotations.h"

namespace tb::retarget {
namespace {

// Upstream's tolerance for a home transform: float32 or 5-decimal matrices pass, transposed or scaled ones do not.
constexpr double kHomeTolerance = 1e-4;

GroupType EngagePermittedGroup() { return GroupType("engage_permitted", {SlotType::Bool("permitted")}); }

}  // namespace

ControllerPose ParseControllerPose(std::string_view name) {
  if (name == "grip") return ControllerPose::kGrip;
  if (name == "aim") return ControllerPose::kAim;
  TB_THROW("controller_pose must be 'grip' or 'aim', got '", name, "'.");
}

void ValidateHomeTransform(const Eigen::Matrix4d& t, std::string_view prefix) {
  TB_THROW_UNLESS(t.allFinite(), prefix, "home_base_T_ee must be finite");
  const Eigen::RowVector4d bottom = t.row(3);
  TB_THROW_UNLESS((bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= kHomeTolerance, prefix,
                  "home_base_T_ee's bottom row must be [0, 0, 0, 1] (is it transposed?), got [", bottom(0), ", ",
                  bottom(1), ", ", bottom(2), ", ", bottom(3), "]");
  const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
  TB_THROW_UNLESS((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kHomeTolerance, prefix,
                  "home_base_T_ee's rotation block must be orthonormal (no scale or shear)");
  TB_THROW_UNLESS(std::abs(r.determinant() - 1.0) <= kHomeTolerance, prefix,
                  "home_base_T_ee's rotation block must be a proper rotation (det = 1), got det ", r.determinant());
}

SO101ClutchRetargeter::SO101ClutchRetargeter(std::string name, SO101ClutchConfig config)
    : Node(std::move(name)), config_(std::move(config)) {
  const std::string prefix = "SO101ClutchRetargeter(): node '" + this->name() + "': ";
  TB_THROW_UNLESS(std::isfinite(config_.position_scale) && config_.position_scale > 0, prefix,
                  "position_scale must be positive and finite, got: ", config_.position_scale);
  TB_THROW_UNLESS(std::isfinite(config_.squeeze_threshold) && config_.squeeze_threshold >= 0 &&
                      config_.squeeze_threshold < 1,
                  prefix, "squeeze_threshold must be finite and in [0, 1), got: ", config_.squeeze_threshold);
  ValidateHomeTransform(config_.home_base_T_ee, prefix);
  Seed(config_.home_base_T_ee);

  AddInput(config_.input_device, ControllerInput(), /*optional=*/true);
  AddInput(std::string(kMeasuredInput), TransformMatrix(), /*optional=*/true);
  AddInput(std::string(kEngagePermittedInput), EngagePermittedGroup(), /*optional=*/true);
  AddOutput(std::string(kEePoseOutput), GroupType("ee_pose", {SlotType::Array("pose", DType::kFloat32, {7})}),
            /*optional=*/false);
}

std::vector<std::string> SO101ClutchRetargeter::OutputElementLabels(std::size_t /*output*/) const {
  return kPoseLabels;
}

void SO101ClutchRetargeter::SetHomeBaseTEe(const Eigen::Matrix4d& home_base_T_ee) {
  ValidateHomeTransform(home_base_T_ee, "SO101ClutchRetargeter::SetHomeBaseTEe(): node '" + name() + "': ");
  config_.home_base_T_ee = home_base_T_ee;
  Seed(home_base_T_ee);
}

void SO101ClutchRetargeter::Seed(const Eigen::Matrix4d& home_base_T_ee) {
  last_position_ = home_base_T_ee.topRightCorner<3, 1>();
  last_rotation_ = QuaternionFromMatrix(home_base_T_ee.topLeftCorner<3, 3>());
  home_position_ = last_position_;
  home_rotation_ = last_rotation_;
  WritePose(last_position_, last_rotation_, last_pose_);
  engaged_ = false;  // re-armed: the next engaged frame latches from this pose
}

void SO101ClutchRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (context.reset) Seed(config_.home_base_T_ee);  // then this frame is processed, and may latch at once
  std::span<float> out = outputs[0].mutable_array<float>(0);
  const GroupBuffer& controller = inputs[0];
  const GroupBuffer& measured = inputs[1];
  const GroupBuffer& permission = inputs[2];

  const bool aim = config_.controller_pose == ControllerPose::kAim;
  bool follow = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  if (controller.present() && controller.bool_at(aim ? kControllerAimIsValid : kControllerGripIsValid)) {
    position = ReadVector3(controller.array<float>(aim ? kControllerAimPosition : kControllerGripPosition));
    const std::optional<Eigen::Quaterniond> read =
        ReadQuaternion(controller.array<float>(aim ? kControllerAimOrientation : kControllerGripOrientation));
    const double squeeze = controller.float_at(kControllerSqueezeValue);
    // `squeeze > threshold` is false for NaN, so a NaN squeeze releases.
    follow = position.allFinite() && read.has_value() && context.execution_state == ExecutionState::kRunning &&
             squeeze > config_.squeeze_threshold;
    if (read) rotation = *read;
  }
  if (!follow) {
    engaged_ = false;  // released: the next engaged frame latches afresh
  } else {
    if (!engaged_) {
      const bool refused = permission.present() && !permission.bool_at(0);
      if (!refused) {  // latch: the follower's measured position if known, the last command's rotation always
        home_position_ = last_position_;
        if (measured.present()) {
          const Eigen::Vector3d t = ReadTransform(measured.array<float>(0)).topRightCorner<3, 1>();
          if (t.allFinite()) home_position_ = t;
        }
        home_rotation_ = last_rotation_;
        origin_position_ = position;
        origin_rotation_ = rotation;
        engaged_ = true;
      }
    }
    if (engaged_) {
      last_position_ = home_position_ + config_.position_scale * (position - origin_position_);
      last_rotation_ = ((rotation * origin_rotation_.conjugate()).normalized() * home_rotation_).normalized();
      WritePose(last_position_, last_rotation_, last_pose_);
    }
  }
  for (std::size_t i = 0; i < last_pose_.size(); ++i) out[i] = last_pose_[i];
}

}  // namespace tb::retarget
