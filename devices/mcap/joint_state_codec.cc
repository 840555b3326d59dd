#include "devices/mcap/joint_state_codec.h"

#include <flatbuffers/flatbuffers.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "devices/mcap/joint_state_bfbs_generated.h"
#include "devices/mcap/joint_state_generated.h"
#include "retarget/core/error.h"

namespace tb::mcap {

std::span<const std::uint8_t> JointStateBinarySchema() {
  return {core::JointStateOutputRecordBinarySchema::data(), core::JointStateOutputRecordBinarySchema::size()};
}

struct JointStateEncoder::Impl {
  flatbuffers::FlatBufferBuilder builder{1024};
  std::vector<flatbuffers::Offset<core::JointState>> joints;
};

JointStateEncoder::JointStateEncoder() : impl_(std::make_unique<Impl>()) {}
JointStateEncoder::~JointStateEncoder() = default;

std::span<const std::uint8_t> JointStateEncoder::Encode(const JointStateFrame& frame) {
  flatbuffers::FlatBufferBuilder& builder = impl_->builder;
  builder.Clear();
  impl_->joints.clear();
  bool has_velocity = false;
  bool has_effort = false;
  for (const JointSample& joint : frame.joints) {
    has_velocity = has_velocity || joint.has_velocity;
    has_effort = has_effort || joint.has_effort;
    const auto name = builder.CreateString(joint.name);
    impl_->joints.push_back(core::CreateJointState(builder, name, static_cast<float>(joint.position),
                                                   static_cast<float>(joint.velocity),
                                                   static_cast<float>(joint.effort), joint.valid));
  }
  const auto joints = builder.CreateVector(impl_->joints);
  const auto device_id = builder.CreateString(frame.device_id);
  const auto output = core::CreateJointStateOutput(builder, joints, device_id, has_velocity, has_effort);
  const core::DeviceDataTimestamp timestamp(frame.arrival_time_ns, frame.sample_time_ns, frame.sample_time_ns);
  builder.Finish(core::CreateJointStateOutputRecord(builder, output, &timestamp));
  return {builder.GetBufferPointer(), builder.GetSize()};
}

bool DecodeJointStateRecord(std::span<const std::uint8_t> data, JointStateFrame& frame) {
  // FlatBuffers reads its scalars in place and needs the buffer aligned (8 bytes: the int64 timestamps), but an MCAP
  // message payload sits at any offset of its chunk. Misaligned payloads are copied into an aligned scratch buffer
  // that only grows, so steady-state decoding does not allocate.
  if (reinterpret_cast<std::uintptr_t>(data.data()) % alignof(std::uint64_t) != 0) {
    thread_local std::vector<std::uint64_t> aligned;
    aligned.resize((data.size() + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t));
    std::memcpy(aligned.data(), data.data(), data.size());
    data = std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(aligned.data()), data.size());
  }
  flatbuffers::Verifier verifier(data.data(), data.size());
  TB_THROW_UNLESS(verifier.VerifyBuffer<core::JointStateOutputRecord>(nullptr),
                  "DecodeJointStateRecord(): a ", data.size(),
                  "-byte message is not a valid core.JointStateOutputRecord");
  const core::JointStateOutputRecord* record = flatbuffers::GetRoot<core::JointStateOutputRecord>(data.data());
  if (const core::DeviceDataTimestamp* timestamp = record->timestamp()) {
    frame.arrival_time_ns = timestamp->available_time_local_common_clock();
    frame.sample_time_ns = timestamp->sample_time_local_common_clock();
  }
  const core::JointStateOutput* output = record->data();
  if (output == nullptr) {
    frame.joints.clear();
    return false;
  }
  frame.device_id.assign(output->device_id() != nullptr ? output->device_id()->string_view() : "");
  const auto* joints = output->joints();
  const std::size_t count = joints != nullptr ? joints->size() : 0;
  frame.joints.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const core::JointState* in = joints->Get(static_cast<flatbuffers::uoffset_t>(i));
    JointSample& out = frame.joints[i];
    out.name.assign(in->name()->string_view());
    out.position = in->position();
    out.velocity = in->velocity();
    out.effort = in->effort();
    out.valid = in->valid();
    out.has_velocity = output->has_velocity();
    out.has_effort = output->has_effort();
  }
  return true;
}

}  // namespace tb::mcap
