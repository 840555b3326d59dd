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
  return VisitDType(type_->slot(slot).dtype(), [&]<class T>(std::type_identity<T>) {
    return static_cast<double>(reinterpret_cast<const T*>(data)[i]);
  });
}

void GroupBuffer::set_array_element_from_double(std::size_t slot, std::size_t i, double value) {
  std::byte* data = MutableSlot(slot, SlotKind::kArray);
  assert(i < NumElements(slot));
  VisitDType(type_->slot(slot).dtype(),
             [&]<class T>(std::type_identity<T>) { reinterpret_cast<T*>(data)[i] = static_cast<T>(value); });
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
