#pragma once

// GroupBuffer: the storage for one group value, allocated once when a graph is built and reused every frame.

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

#include "retarget/core/joint_state.h"
#include "retarget/graph/tensor_types.h"

namespace tb::retarget {

namespace internal {
template <typename T>
constexpr DType DTypeOf() {
  if constexpr (std::is_same_v<T, float>) return DType::kFloat32;
  else if constexpr (std::is_same_v<T, double>) return DType::kFloat64;
  else if constexpr (std::is_same_v<T, std::int32_t>) return DType::kInt32;
  else if constexpr (std::is_same_v<T, std::int64_t>) return DType::kInt64;
  else {
    static_assert(std::is_same_v<T, std::uint8_t>, "array element type must be float, double, int32, int64 or uint8");
    return DType::kUInt8;
  }
}
}  // namespace internal

/// The value of one group: every slot's data plus whether the group is present.
///
/// A buffer starts absent. Any write through a mutable accessor makes it present; set_absent() makes it absent
/// again without touching the slot data. The data of an absent group has no meaning (it may be stale), so
/// check present() first. Accessors check the slot kind in debug builds only, because they sit in the per-frame path.
class GroupBuffer {
 public:
  /// Keeps a reference to `type`, which must outlive the buffer.
  explicit GroupBuffer(const GroupType& type);

  GroupBuffer(const GroupBuffer&) = delete;
  GroupBuffer& operator=(const GroupBuffer&) = delete;
  GroupBuffer(GroupBuffer&&) noexcept = default;
  GroupBuffer& operator=(GroupBuffer&&) noexcept = default;

  const GroupType& type() const { return *type_; }
  bool present() const { return present_; }
  void set_absent() { present_ = false; }
  void set_present() { present_ = true; }

  double float_at(std::size_t slot) const { return *reinterpret_cast<const double*>(Slot(slot, SlotKind::kFloat)); }
  std::int64_t int_at(std::size_t slot) const {
    return *reinterpret_cast<const std::int64_t*>(Slot(slot, SlotKind::kInt));
  }
  bool bool_at(std::size_t slot) const { return *Slot(slot, SlotKind::kBool) != std::byte{0}; }

  void set_float(std::size_t slot, double value) {
    *reinterpret_cast<double*>(MutableSlot(slot, SlotKind::kFloat)) = value;
  }
  void set_int(std::size_t slot, std::int64_t value) {
    *reinterpret_cast<std::int64_t*>(MutableSlot(slot, SlotKind::kInt)) = value;
  }
  void set_bool(std::size_t slot, bool value) { *MutableSlot(slot, SlotKind::kBool) = value ? std::byte{1} : std::byte{0}; }

  /// The elements of an array slot in row-major order. T must match the slot's dtype.
  template <typename T>
  std::span<const T> array(std::size_t slot) const {
    assert(type_->slot(slot).dtype() == internal::DTypeOf<T>());
    return {reinterpret_cast<const T*>(Slot(slot, SlotKind::kArray)), NumElements(slot)};
  }
  template <typename T>
  std::span<T> mutable_array(std::size_t slot) {
    assert(type_->slot(slot).dtype() == internal::DTypeOf<T>());
    return {reinterpret_cast<T*>(MutableSlot(slot, SlotKind::kArray)), NumElements(slot)};
  }

  /// The bytes of an array slot of any dtype, row-major (for generic copiers such as the Python module).
  std::span<const std::byte> array_bytes(std::size_t slot) const {
    return {Slot(slot, SlotKind::kArray), NumElements(slot) * DTypeSize(type_->slot(slot).dtype())};
  }
  std::span<std::byte> mutable_array_bytes(std::size_t slot) {
    return {MutableSlot(slot, SlotKind::kArray), NumElements(slot) * DTypeSize(type_->slot(slot).dtype())};
  }

  /// Element `i` of an array slot of any dtype, converted to double (for generic consumers and writers).
  double array_element_as_double(std::size_t slot, std::size_t i) const;
  /// Writes element `i` of an array slot of any dtype, converting from double.
  void set_array_element_from_double(std::size_t slot, std::size_t i, double value);

  const JointStateFrame& joint_state(std::size_t slot) const {
    assert(type_->slot(slot).kind() == SlotKind::kJointStateFrame);
    return joint_states_[type_->slot_offset(slot)];
  }
  JointStateFrame& mutable_joint_state(std::size_t slot) {
    assert(type_->slot(slot).kind() == SlotKind::kJointStateFrame);
    present_ = true;
    return joint_states_[type_->slot_offset(slot)];
  }

  /// Copies presence and, when present, every slot from a buffer of a compatible type (same layout). Does not
  /// allocate unless a joint-state frame grows.
  void CopyFrom(const GroupBuffer& other);

 private:
  const std::byte* Slot(std::size_t slot, [[maybe_unused]] SlotKind kind) const {
    assert(slot < type_->size() && type_->slot(slot).kind() == kind);
    return storage_.get() + type_->slot_offset(slot);
  }
  std::byte* MutableSlot(std::size_t slot, SlotKind kind) {
    present_ = true;
    return const_cast<std::byte*>(Slot(slot, kind));
  }
  std::size_t NumElements(std::size_t slot) const {
    return static_cast<std::size_t>(type_->slot(slot).num_elements());
  }

  const GroupType* type_;
  // operator new[] aligns to at least alignof(std::max_align_t), and every slot offset is a multiple of 8.
  std::unique_ptr<std::byte[]> storage_;
  std::vector<JointStateFrame> joint_states_;
  bool present_ = false;
};

}  // namespace tb::retarget
