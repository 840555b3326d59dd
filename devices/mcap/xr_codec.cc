#include "devices/mcap/xr_codec.h"

#include <flatbuffers/flatbuffers.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "devices/mcap/xr_controller_bfbs_generated.h"
#include "devices/mcap/xr_controller_generated.h"
#include "devices/mcap/xr_hand_bfbs_generated.h"
#include "devices/mcap/xr_hand_generated.h"
#include "devices/mcap/xr_head_bfbs_generated.h"
#include "devices/mcap/xr_head_generated.h"
#include "devices/mcap/xr_pedals_bfbs_generated.h"
#include "devices/mcap/xr_pedals_generated.h"
#include "retarget/core/error.h"

namespace tb::mcap {
namespace {

using devices::XrPose;
using devices::XrTimestamp;

core::Pose ToFb(const XrPose& pose) {
  const auto& p = pose.position;
  const auto& q = pose.orientation_xyzw;
  return core::Pose(core::Point(p[0], p[1], p[2]), core::Quaternion(q[0], q[1], q[2], q[3]));
}

void FromFb(const core::Pose& in, bool valid, XrPose& out) {
  out.position = {in.position().x(), in.position().y(), in.position().z()};
  out.orientation_xyzw = {in.orientation().x(), in.orientation().y(), in.orientation().z(), in.orientation().w()};
  out.valid = valid;
}

core::DeviceDataTimestamp ToFb(const XrTimestamp& t) {
  return core::DeviceDataTimestamp(t.available_ns, t.sample_ns, t.raw_device_ns);
}

XrTimestamp FromFb(const core::DeviceDataTimestamp* t) {
  if (t == nullptr) return {};
  return {t->available_time_local_common_clock(), t->sample_time_local_common_clock(),
          t->sample_time_raw_device_clock()};
}

// FlatBuffers reads scalars in place and needs the buffer aligned (8 bytes: the int64 timestamps), but an MCAP
// message payload sits at any offset of its chunk. Misaligned payloads are copied into an aligned scratch buffer
// that only grows, so steady-state decoding does not allocate.
std::span<const std::uint8_t> Aligned(std::span<const std::uint8_t> data) {
  if (reinterpret_cast<std::uintptr_t>(data.data()) % alignof(std::uint64_t) == 0) return data;
  thread_local std::vector<std::uint64_t> aligned;
  aligned.resize((data.size() + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t));
  std::memcpy(aligned.data(), data.data(), data.size());
  return {reinterpret_cast<const std::uint8_t*>(aligned.data()), data.size()};
}

// The verified root of `data`, or a tb::Error naming the function and the record type.
template <typename Record>
const Record* VerifiedRoot(std::span<const std::uint8_t>& data, const char* function, std::string_view type) {
  data = Aligned(data);
  flatbuffers::Verifier verifier(data.data(), data.size());
  TB_THROW_UNLESS(verifier.VerifyBuffer<Record>(nullptr), function, "(): a ", data.size(),
                  "-byte message is not a valid ", type);
  return flatbuffers::GetRoot<Record>(data.data());
}

template <typename Schema>
std::span<const std::uint8_t> BinarySchemaOf() {
  return {Schema::data(), Schema::size()};
}

}  // namespace

std::span<const std::uint8_t> HeadBinarySchema() { return BinarySchemaOf<core::HeadPoseRecordBinarySchema>(); }
std::span<const std::uint8_t> HandBinarySchema() { return BinarySchemaOf<core::HandPoseRecordBinarySchema>(); }
std::span<const std::uint8_t> ControllerBinarySchema() {
  return BinarySchemaOf<core::ControllerSnapshotRecordBinarySchema>();
}
std::span<const std::uint8_t> PedalBinarySchema() {
  return BinarySchemaOf<core::Generic3AxisPedalOutputRecordBinarySchema>();
}

struct XrEncoder::Impl {
  // A hand record is about 1 KB (26 joints of 36 bytes); the builder never has to grow past its first size.
  flatbuffers::FlatBufferBuilder builder{2048};

  std::span<const std::uint8_t> Finished() { return {builder.GetBufferPointer(), builder.GetSize()}; }
};

XrEncoder::XrEncoder() : impl_(std::make_unique<Impl>()) {}
XrEncoder::~XrEncoder() = default;

std::span<const std::uint8_t> XrEncoder::Encode(const devices::HeadSample& sample) {
  flatbuffers::FlatBufferBuilder& builder = impl_->builder;
  builder.Clear();
  flatbuffers::Offset<core::HeadPose> data;
  if (sample.present) {
    const core::Pose pose = ToFb(sample.pose);
    data = core::CreateHeadPose(builder, &pose, sample.pose.valid, sample.is_tracked);
  }
  const core::DeviceDataTimestamp timestamp = ToFb(sample.timestamp);
  builder.Finish(core::CreateHeadPoseRecord(builder, data, &timestamp));
  return impl_->Finished();
}

std::span<const std::uint8_t> XrEncoder::Encode(const devices::HandSample& sample) {
  flatbuffers::FlatBufferBuilder& builder = impl_->builder;
  builder.Clear();
  flatbuffers::Offset<core::HandPose> data;
  if (sample.present) {
    std::array<core::HandJointPose, devices::kHandJointCount> poses;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const devices::HandJointSample& joint = sample.joints[i];
      poses[i] = core::HandJointPose(ToFb(joint.pose), joint.pose.valid, joint.radius);
    }
    const core::HandJoints joints{flatbuffers::span<const core::HandJointPose, devices::kHandJointCount>(poses)};
    data = core::CreateHandPose(builder, &joints);
  }
  const core::DeviceDataTimestamp timestamp = ToFb(sample.timestamp);
  builder.Finish(core::CreateHandPoseRecord(builder, data, &timestamp));
  return impl_->Finished();
}

std::span<const std::uint8_t> XrEncoder::Encode(const devices::ControllerSample& sample) {
  flatbuffers::FlatBufferBuilder& builder = impl_->builder;
  builder.Clear();
  flatbuffers::Offset<core::ControllerSnapshot> data;
  if (sample.present) {
    const core::ControllerPose grip(ToFb(sample.grip), sample.grip.valid);
    const core::ControllerPose aim(ToFb(sample.aim), sample.aim.valid);
    const core::ControllerInputState inputs(sample.primary_click, sample.secondary_click, sample.thumbstick_click,
                                            sample.menu_click, sample.thumbstick_x, sample.thumbstick_y,
                                            sample.squeeze, sample.trigger);
    data = core::CreateControllerSnapshot(builder, &grip, &aim, &inputs);
  }
  const core::DeviceDataTimestamp timestamp = ToFb(sample.timestamp);
  builder.Finish(core::CreateControllerSnapshotRecord(builder, data, &timestamp));
  return impl_->Finished();
}

std::span<const std::uint8_t> XrEncoder::Encode(const devices::PedalSample& sample) {
  flatbuffers::FlatBufferBuilder& builder = impl_->builder;
  builder.Clear();
  flatbuffers::Offset<core::Generic3AxisPedalOutput> data;
  if (sample.present) {
    data = core::CreateGeneric3AxisPedalOutput(builder, sample.left_pedal, sample.right_pedal, sample.rudder);
  }
  const core::DeviceDataTimestamp timestamp = ToFb(sample.timestamp);
  builder.Finish(core::CreateGeneric3AxisPedalOutputRecord(builder, data, &timestamp));
  return impl_->Finished();
}

void DecodeHeadRecord(std::span<const std::uint8_t> data, devices::HeadSample& sample) {
  const auto* record = VerifiedRoot<core::HeadPoseRecord>(data, "DecodeHeadRecord", kHeadSchemaName);
  sample = devices::HeadSample{};
  sample.timestamp = FromFb(record->timestamp());
  const core::HeadPose* head = record->data();
  if (head == nullptr) return;  // the tracker was inactive
  TB_THROW_UNLESS(head->pose() != nullptr, "DecodeHeadRecord(): a ", kHeadSchemaName,
                  " message's data has no pose (upstream always writes it)");
  FromFb(*head->pose(), head->is_valid(), sample.pose);
  sample.is_tracked = head->is_tracked();
  sample.present = true;
}

void DecodeHandRecord(std::span<const std::uint8_t> data, devices::HandSample& sample) {
  const auto* record = VerifiedRoot<core::HandPoseRecord>(data, "DecodeHandRecord", kHandSchemaName);
  sample.present = false;
  sample.timestamp = FromFb(record->timestamp());
  sample.joints = {};
  const core::HandPose* hand = record->data();
  if (hand == nullptr) return;  // the hand was not tracked
  TB_THROW_UNLESS(hand->joints() != nullptr, "DecodeHandRecord(): a ", kHandSchemaName,
                  " message's data has no joints (upstream always writes all 26)");
  const auto* poses = hand->joints()->poses();
  for (std::size_t i = 0; i < devices::kHandJointCount; ++i) {
    const core::HandJointPose* in = poses->Get(static_cast<flatbuffers::uoffset_t>(i));
    FromFb(in->pose(), in->is_valid(), sample.joints[i].pose);
    sample.joints[i].radius = in->radius();
  }
  sample.present = true;
}

void DecodeControllerRecord(std::span<const std::uint8_t> data, devices::ControllerSample& sample) {
  const auto* record =
      VerifiedRoot<core::ControllerSnapshotRecord>(data, "DecodeControllerRecord", kControllerSchemaName);
  sample = devices::ControllerSample{};
  sample.timestamp = FromFb(record->timestamp());
  const core::ControllerSnapshot* snapshot = record->data();
  if (snapshot == nullptr) return;  // the controller was inactive
  const char* missing = snapshot->grip_pose() == nullptr ? "grip_pose"
                        : snapshot->aim_pose() == nullptr ? "aim_pose"
                        : snapshot->inputs() == nullptr  ? "inputs"
                                                         : nullptr;
  TB_THROW_UNLESS(missing == nullptr, "DecodeControllerRecord(): a ", kControllerSchemaName,
                  " message's data has no ", missing, " (upstream always writes it)");
  FromFb(snapshot->grip_pose()->pose(), snapshot->grip_pose()->is_valid(), sample.grip);
  FromFb(snapshot->aim_pose()->pose(), snapshot->aim_pose()->is_valid(), sample.aim);
  const core::ControllerInputState& inputs = *snapshot->inputs();
  sample.primary_click = inputs.primary_click();
  sample.secondary_click = inputs.secondary_click();
  sample.thumbstick_click = inputs.thumbstick_click();
  sample.menu_click = inputs.menu_click();
  sample.thumbstick_x = inputs.thumbstick_x();
  sample.thumbstick_y = inputs.thumbstick_y();
  sample.squeeze = inputs.squeeze_value();
  sample.trigger = inputs.trigger_value();
  sample.present = true;
}

void DecodePedalRecord(std::span<const std::uint8_t> data, devices::PedalSample& sample) {
  const auto* record =
      VerifiedRoot<core::Generic3AxisPedalOutputRecord>(data, "DecodePedalRecord", kPedalSchemaName);
  sample = devices::PedalSample{};
  sample.timestamp = FromFb(record->timestamp());
  const core::Generic3AxisPedalOutput* pedals = record->data();
  if (pedals == nullptr) return;  // the device was inactive
  sample.left_pedal = pedals->left_pedal();
  sample.right_pedal = pedals->right_pedal();
  sample.rudder = pedals->rudder();
  sample.present = true;
}

}  // namespace tb::mcap
