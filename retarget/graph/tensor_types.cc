#include "retarget/graph/tensor_types.h"

#include <array>
#include <utility>

#include "retarget/core/error.h"

namespace tb::retarget {
namespace {

constexpr std::array<std::pair<DType, std::string_view>, 5> kDTypeNames{{
    {DType::kFloat32, "float32"},
    {DType::kFloat64, "float64"},
    {DType::kInt32, "int32"},
    {DType::kInt64, "int64"},
    {DType::kUInt8, "uint8"},
}};

constexpr std::size_t kSlotAlignment = 8;

std::size_t AlignUp(std::size_t bytes) { return (bytes + kSlotAlignment - 1) / kSlotAlignment * kSlotAlignment; }

std::string DescribeSlotList(const GroupType& group) {
  std::string out = group.name() + " {";
  for (std::size_t i = 0; i < group.size(); ++i) {
    if (i > 0) out += ", ";
    out += group.slot(i).DescribeType() + " " + group.slot(i).name();
  }
  return out + "}";
}

}  // namespace

std::string_view DTypeName(DType dtype) {
  for (const auto& [value, name] : kDTypeNames) {
    if (value == dtype) return name;
  }
  TB_DEMAND(false);
}

std::size_t DTypeSize(DType dtype) {
  return VisitDType(dtype, []<class T>(std::type_identity<T>) { return sizeof(T); });
}

DType ParseDType(std::string_view name) {
  for (const auto& [value, known] : kDTypeNames) {
    if (known == name) return value;
  }
  TB_THROW("ParseDType(): unknown dtype '", name, "'; expected one of [float32, float64, int32, int64, uint8]");
}

SlotType::SlotType(std::string name, SlotKind kind, DType dtype, std::vector<std::int64_t> shape)
    : name_(std::move(name)), kind_(kind), dtype_(dtype), shape_(std::move(shape)), num_elements_(1) {
  for (std::int64_t dim : shape_) {
    TB_THROW_UNLESS(dim >= 0, "SlotType::Array(): slot '", name_, "' has a negative dimension ", dim);
    num_elements_ *= dim;
  }
}

SlotType SlotType::Float(std::string name) { return SlotType(std::move(name), SlotKind::kFloat, DType::kFloat64, {}); }
SlotType SlotType::Int(std::string name) { return SlotType(std::move(name), SlotKind::kInt, DType::kInt64, {}); }
SlotType SlotType::Bool(std::string name) { return SlotType(std::move(name), SlotKind::kBool, DType::kUInt8, {}); }
SlotType SlotType::Array(std::string name, DType dtype, std::vector<std::int64_t> shape) {
  return SlotType(std::move(name), SlotKind::kArray, dtype, std::move(shape));
}
SlotType SlotType::JointStateFrame(std::string name) {
  return SlotType(std::move(name), SlotKind::kJointStateFrame, DType::kUInt8, {});
}

bool SlotType::IsCompatibleWith(const SlotType& other) const {
  if (kind_ != other.kind_) return false;
  if (kind_ != SlotKind::kArray) return true;
  return dtype_ == other.dtype_ && shape_ == other.shape_;
}

std::string SlotType::DescribeType() const {
  switch (kind_) {
    case SlotKind::kFloat: return "float";
    case SlotKind::kInt: return "int";
    case SlotKind::kBool: return "bool";
    case SlotKind::kJointStateFrame: return "joint_state_frame";
    case SlotKind::kArray: {
      std::string out(DTypeName(dtype_));
      out += "[";
      for (std::size_t i = 0; i < shape_.size(); ++i) {
        if (i > 0) out += ",";
        out += std::to_string(shape_[i]);
      }
      return out + "]";
    }
  }
  TB_DEMAND(false);
}

GroupType::GroupType(std::string name, std::vector<SlotType> slots) : name_(std::move(name)), slots_(std::move(slots)) {
  offsets_.reserve(slots_.size());
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      TB_THROW_UNLESS(slots_[i].name() != slots_[j].name(), "GroupType(): group '", name_, "' has two slots named '",
                      slots_[i].name(), "'");
    }
    const SlotType& slot = slots_[i];
    switch (slot.kind()) {
      case SlotKind::kJointStateFrame:
        offsets_.push_back(num_joint_state_slots_++);
        break;
      case SlotKind::kArray:
        offsets_.push_back(storage_bytes_);
        storage_bytes_ += AlignUp(static_cast<std::size_t>(slot.num_elements()) * DTypeSize(slot.dtype()));
        break;
      default:  // scalars: a double, an int64 or a bool, each in one 8-byte word
        offsets_.push_back(storage_bytes_);
        storage_bytes_ += kSlotAlignment;
        break;
    }
  }
}

GroupType GroupType::NamedScalars(std::string name, const std::vector<std::string>& labels) {
  std::vector<SlotType> slots;
  slots.reserve(labels.size());
  for (const std::string& label : labels) slots.push_back(SlotType::Float(label));
  GroupType group(std::move(name), std::move(slots));
  group.named_slots_ = true;
  return group;
}

std::optional<std::size_t> GroupType::FindSlot(std::string_view slot_name) const {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].name() == slot_name) return i;
  }
  return std::nullopt;
}

std::size_t GroupType::SlotIndex(std::string_view slot_name) const {
  std::optional<std::size_t> index = FindSlot(slot_name);
  TB_THROW_UNLESS(index.has_value(), "GroupType::SlotIndex(): group '", name_, "' has no slot '", slot_name,
                  "'; its slots are ", FormatNameList(SlotNames()));
  return *index;
}

std::vector<std::string> GroupType::SlotNames() const {
  std::vector<std::string> names;
  names.reserve(slots_.size());
  for (const SlotType& slot : slots_) names.push_back(slot.name());
  return names;
}

std::string GroupType::Describe() const {
  if (named_slots_) return name_ + " " + FormatNameList(SlotNames());
  return DescribeSlotList(*this);
}

std::optional<std::string> CheckCompatibility(const PortSpec& expected, const PortSpec& given) {
  if (given.optional && !expected.optional) {
    return tb::internal::Concat("cannot connect optional output '", given.name, "' to required input '", expected.name,
                            "' (the output may be absent; put a node with a required output in between)");
  }
  const GroupType& want = expected.type;
  const GroupType& have = given.type;
  if (want.size() != have.size()) {
    return tb::internal::Concat("group size mismatch: expected ", want.size(), " slots (", want.Describe(), "), given ",
                            have.size(), " slots (", have.Describe(), ")");
  }
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (!want.slot(i).IsCompatibleWith(have.slot(i))) {
      return tb::internal::Concat("slot ", i, " type mismatch: expected ", want.slot(i).DescribeType(), " '",
                              want.slot(i).name(), "', given ", have.slot(i).DescribeType(), " '", have.slot(i).name(),
                              "'");
    }
  }
  if (want.has_named_slots() && have.has_named_slots() && want.SlotNames() != have.SlotNames()) {
    return tb::internal::Concat("names differ: expected ", FormatNameList(want.SlotNames()), ", given ",
                            FormatNameList(have.SlotNames()), " (names are matched in order)");
  }
  return std::nullopt;
}

}  // namespace tb::retarget
