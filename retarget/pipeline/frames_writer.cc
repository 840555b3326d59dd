#include "retarget/pipeline/frames_jsonl.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <span>
#include <string>

#include "retarget/core/error.h"

namespace tb::pipeline {
namespace {

using retarget::GroupBuffer;
using retarget::GroupType;
using retarget::SlotKind;
using retarget::SlotType;
using retarget::VisitDType;

// ---- writing ----

void AppendString(std::string_view text, std::string& out) {
  constexpr std::string_view kHex = "0123456789abcdef";
  out += '"';
  for (char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          const auto byte = static_cast<unsigned char>(c);
          out += "\\u00";
          out += kHex[byte >> 4];
          out += kHex[byte & 0xF];
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

template <typename T>
void AppendNumber(T value, std::string& out) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(value)) {
      out += '"';
      out += kNaN;
      out += '"';
      return;
    }
    if (std::isinf(value)) {
      out += '"';
      out += value > 0 ? kInfinity : kNegativeInfinity;
      out += '"';
      return;
    }
  }
  // Shortest round-trip form for floating point (a float as a float, so 0.1f is "0.1"); exact for integers.
  constexpr std::size_t kMaxChars = 32;
  std::array<char, kMaxChars> chars{};
  std::to_chars_result result{};
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    result = std::to_chars(chars.data(), chars.data() + chars.size(), static_cast<unsigned>(value));
  } else {
    result = std::to_chars(chars.data(), chars.data() + chars.size(), value);
  }
  TB_DEMAND(result.ec == std::errc());
  out.append(chars.data(), result.ptr);
}

template <typename T>
void AppendLevel(std::span<const T> data, const std::vector<std::int64_t>& shape, std::size_t dim, std::size_t& next,
                 std::string& out) {
  out += '[';
  for (std::int64_t i = 0; i < shape[dim]; ++i) {
    if (i > 0) out += ',';
    if (dim + 1 == shape.size()) {
      AppendNumber(data[next++], out);
    } else {
      AppendLevel(data, shape, dim + 1, next, out);
    }
  }
  out += ']';
}

template <typename T>
void AppendArray(const GroupBuffer& buffer, std::size_t slot, std::string& out) {
  const std::vector<std::int64_t>& shape = buffer.type().slot(slot).shape();
  std::span<const T> data = buffer.array<T>(slot);
  if (shape.empty()) {
    AppendNumber(data[0], out);
    return;
  }
  std::size_t next = 0;
  AppendLevel(data, shape, 0, next, out);
}

void AppendJointStateFrame(const JointStateFrame& frame, std::string& out) {
  out += "{\"device_id\":";
  AppendString(frame.device_id, out);
  out += ",\"joints\":[";
  for (std::size_t j = 0; j < frame.joints.size(); ++j) {
    const JointSample& sample = frame.joints[j];
    if (j > 0) out += ',';
    out += "{\"name\":";
    AppendString(sample.name, out);
    out += ",\"position\":";
    AppendNumber(sample.position, out);
    if (sample.has_velocity) {
      out += ",\"velocity\":";
      AppendNumber(sample.velocity, out);
    }
    if (sample.has_effort) {
      out += ",\"effort\":";
      AppendNumber(sample.effort, out);
    }
    out += sample.valid ? ",\"valid\":true}" : ",\"valid\":false}";
  }
  out += "],\"sample_time_ns\":";
  AppendNumber(frame.sample_time_ns, out);
  out += '}';
}

void AppendSlot(const GroupBuffer& buffer, std::size_t slot, std::string& out) {
  const SlotType& type = buffer.type().slot(slot);
  switch (type.kind()) {
    case SlotKind::kFloat: AppendNumber(buffer.float_at(slot), out); return;
    case SlotKind::kInt: AppendNumber(buffer.int_at(slot), out); return;
    case SlotKind::kBool: out += buffer.bool_at(slot) ? "true" : "false"; return;
    case SlotKind::kArray:
      VisitDType(type.dtype(), [&]<class T>(std::type_identity<T>) { AppendArray<T>(buffer, slot, out); });
      return;
    case SlotKind::kJointStateFrame: AppendJointStateFrame(buffer.joint_state(slot), out); return;
  }
  TB_DEMAND(false);
}

std::string Key(std::string_view name) {
  std::string out;
  AppendString(name, out);
  out += ':';
  return out;
}

}  // namespace

// ---- FrameWriter ----

FrameWriter::FrameWriter(const retarget::Graph& graph) : graph_(&graph) {
  for (std::size_t i = 0; i < graph.num_outputs(); ++i) {
    const retarget::GraphOutputId id{i};
    output_keys_.push_back(Key(graph.output_name(id)));
    std::vector<std::string> slots;
    const GroupType& type = graph.output(id).type();
    for (std::size_t slot = 0; slot < type.size(); ++slot) slots.push_back(Key(type.slot(slot).name()));
    slot_keys_.push_back(std::move(slots));
  }
}

void FrameWriter::AppendLine(std::int64_t t_ns, std::string& out) const {
  out += "{\"t_ns\":";
  AppendNumber(t_ns, out);
  out += ",\"outputs\":{";
  for (std::size_t i = 0; i < output_keys_.size(); ++i) {
    if (i > 0) out += ',';
    out += output_keys_[i];
    const GroupBuffer& buffer = graph_->output(retarget::GraphOutputId{i});
    if (!buffer.present()) {
      out += "null";
      continue;
    }
    out += '{';
    for (std::size_t slot = 0; slot < slot_keys_[i].size(); ++slot) {
      if (slot > 0) out += ',';
      out += slot_keys_[i][slot];
      AppendSlot(buffer, slot, out);
    }
    out += '}';
  }
  out += "}}\n";
}

}  // namespace tb::pipeline
