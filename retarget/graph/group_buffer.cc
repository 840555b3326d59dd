#include "retarget/graph/group_buffer.h"

#include "retarget/core/error.h"

namespace tb::retarget {

GroupBuffer::GroupBuffer(const GroupType& type)
    : type_(&type),
      storage_(std::make_unique<std::byte[]>(type.storage_bytes())),  // value-initialised: all slots start at zero
      joint_states_(type.num_joint_state_slots()) {}

double GroupBuffer::array_element_as_double(std::size_t slot, std::size_t i) const {
  const std::byte* data = Slot(slot, SlotKind::kArray);
  assert(i < NumElements(slot));
  switch (type_->slot(slot).dtype()) {
    case DType::kFloat32: return static_cast<double>(reinterpret_cast<const float*>(data)[i]);
    case DType::kFloat64: return reinterpret_cast<const double*>(data)[i];
    case DType::kInt32: return static_cast<double>(reinterpret_cast<const std::int32_t*>(data)[i]);
    case DType::kInt64: return static_cast<double>(reinterpret_cast<const std::int64_t*>(data)[i]);
    case DType::kUInt8: return static_cast<double>(reinterpret_cast<const std::uint8_t*>(data)[i]);
  }
  TB_DEMAND(false);
}

void GroupBuffer::set_array_element_from_double(std::size_t slot, std::size_t i, double value) {
  std::byte* data = MutableSlot(slot, SlotKind::kArray);
  assert(i < NumElements(slot));
  switch (type_->slot(slot).dtype()) {
    case DType::kFloat32: reinterpret_cast<float*>(data)[i] = static_cast<float>(value); return;
    case DType::kFloat64: reinterpret_cast<double*>(data)[i] = value; return;
    case DType::kInt32: reinterpret_cast<std::int32_t*>(data)[i] = static_cast<std::int32_t>(value); return;
    case DType::kInt64: reinterpret_cast<std::int64_t*>(data)[i] = static_cast<std::int64_t>(value); return;
    case DType::kUInt8: reinterpret_cast<std::uint8_t*>(data)[i] = static_cast<std::uint8_t>(value); return;
  }
  TB_DEMAND(false);
}

void GroupBuffer::CopyFrom(const GroupBuffer& other) {
  TB_DEMAND(type_->storage_bytes() == other.type_->storage_bytes() &&
            joint_states_.size() == other.joint_states_.size());
  present_ = other.present_;
  if (!present_) return;
  std::memcpy(storage_.get(), other.storage_.get(), type_->storage_bytes());
  for (std::size_t i = 0; i < joint_states_.size(); ++i) joint_states_[i] = other.joint_states_[i];
}

}  // namespace tb::retarget
