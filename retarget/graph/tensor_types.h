#pragma once

// The retargeting graph's type system, after Isaac Teleop's (NVIDIA/IsaacTeleop@eb2cbd57:
// src/python/isaacteleop/retargeting_engine/interface/ and .../retargeting_engine/tensor_types/).
//
// A port carries one *group*: an ordered list of named *slots*. A slot is a float, int or bool scalar, a
// fixed-shape array of a fixed dtype, or a device joint-state frame (the record a JointStateSource reads).
//
// Two groups are compatible when they have the same number of slots and every slot has the same kind, dtype and
// shape. Slot and group names are NOT compared (as upstream) -- except for *named scalar groups*, such as a list of
// joint names, where the names are the meaning of the data: there the name lists must be equal and in the same
// order. Upstream's docs promise that check (docs/source/references/retargeting/joint_space.rst); its code does not
// do it, because FloatType's instance check always passes. A named group feeding a plain group (or the reverse) is
// checked structurally only, so fixed-schema outputs such as a gripper command can still feed a labelled
// TensorReorderer input.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "retarget/core/error.h"

namespace tb::retarget {

/// Element type of an array slot. The names match numpy's.
enum class DType : std::uint8_t { kFloat32, kFloat64, kInt32, kInt64, kUInt8 };

std::string_view DTypeName(DType dtype);
std::size_t DTypeSize(DType dtype);
/// Parses "float32", "float64", "int32", "int64" or "uint8"; throws tb::Error listing them otherwise.
DType ParseDType(std::string_view name);

/// Calls `visit(std::type_identity<T>{})` with T the element type `dtype` stores (float, double, std::int32_t,
/// std::int64_t, std::uint8_t) and returns what it returns: the one switch from a DType to its C++ type, for code
/// written once for every element type (`[&]<class T>(std::type_identity<T>) { ... }`).
template <class Visitor>
decltype(auto) VisitDType(DType dtype, Visitor&& visit) {
  switch (dtype) {
    case DType::kFloat32: return visit(std::type_identity<float>{});
    case DType::kFloat64: return visit(std::type_identity<double>{});
    case DType::kInt32: return visit(std::type_identity<std::int32_t>{});
    case DType::kInt64: return visit(std::type_identity<std::int64_t>{});
    case DType::kUInt8: return visit(std::type_identity<std::uint8_t>{});
  }
  TB_DEMAND(false);  // not a DType value
}

enum class SlotKind : std::uint8_t { kFloat, kInt, kBool, kArray, kJointStateFrame };

/// One named slot of a group.
class SlotType {
 public:
  static SlotType Float(std::string name);
  static SlotType Int(std::string name);
  static SlotType Bool(std::string name);
  /// @throws std::exception if a dimension is negative.
  static SlotType Array(std::string name, DType dtype, std::vector<std::int64_t> shape);
  static SlotType JointStateFrame(std::string name);

  const std::string& name() const { return name_; }
  SlotKind kind() const { return kind_; }
  DType dtype() const { return dtype_; }                       ///< arrays only
  const std::vector<std::int64_t>& shape() const { return shape_; }  ///< arrays only
  std::int64_t num_elements() const { return num_elements_; }  ///< 1 for scalars
  bool is_scalar() const { return kind_ == SlotKind::kFloat || kind_ == SlotKind::kInt || kind_ == SlotKind::kBool; }

  /// Kind, dtype and shape equal; the names are not compared.
  bool IsCompatibleWith(const SlotType& other) const;
  /// The type without the name: "float", "bool", "float32[26,3]", "joint_state_frame".
  std::string DescribeType() const;

 private:
  SlotType(std::string name, SlotKind kind, DType dtype, std::vector<std::int64_t> shape);

  std::string name_;
  SlotKind kind_;
  DType dtype_;
  std::vector<std::int64_t> shape_;
  std::int64_t num_elements_;
};

/// An ordered list of slots, with the memory layout a GroupBuffer uses for it.
class GroupType {
 public:
  /// @throws std::exception if two slots share a name.
  GroupType(std::string name, std::vector<SlotType> slots);

  /// A group of float scalars whose slot names are labels (joint names, action element names). Connecting two
  /// named scalar groups requires the same names in the same order.
  static GroupType NamedScalars(std::string name, const std::vector<std::string>& labels);

  const std::string& name() const { return name_; }
  const std::vector<SlotType>& slots() const { return slots_; }
  std::size_t size() const { return slots_.size(); }
  const SlotType& slot(std::size_t i) const { return slots_[i]; }
  bool has_named_slots() const { return named_slots_; }

  std::optional<std::size_t> FindSlot(std::string_view slot_name) const;
  /// @throws std::exception naming the group and listing its slots if there is no slot `slot_name`.
  std::size_t SlotIndex(std::string_view slot_name) const;
  std::vector<std::string> SlotNames() const;

  /// Byte offset of a slot inside a GroupBuffer's storage (every slot is 8-byte aligned). For joint-state slots it
  /// is the index among the group's joint-state slots instead.
  std::size_t slot_offset(std::size_t i) const { return offsets_[i]; }
  std::size_t storage_bytes() const { return storage_bytes_; }
  std::size_t num_joint_state_slots() const { return num_joint_state_slots_; }

  /// A one-line description such as `joints [a, b]` or `hand {float32[26,3], ..., uint8[26]}`.
  std::string Describe() const;

 private:
  std::string name_;
  std::vector<SlotType> slots_;
  bool named_slots_ = false;
  std::vector<std::size_t> offsets_;
  std::size_t storage_bytes_ = 0;
  std::size_t num_joint_state_slots_ = 0;
};

/// A node's input or output: a name, a group type and whether the group may be absent.
struct PortSpec {
  std::string name;
  GroupType type;
  bool optional = false;
};

/// Why `given` (an output) cannot feed `expected` (an input); std::nullopt when it can. The checks, in order:
/// an optional output into a required input, slot count, each slot's kind/dtype/shape, and -- when
/// both sides are named scalar groups -- the slot names and their order.
std::optional<std::string> CheckCompatibility(const PortSpec& expected, const PortSpec& given);

}  // namespace tb::retarget
