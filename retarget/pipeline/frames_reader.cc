#include "retarget/pipeline/frames_jsonl.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <unordered_set>
#include <utility>
#include <vector>

#include "retarget/core/error.h"

namespace tb::pipeline {
namespace {

using nlohmann::json;
using retarget::GroupBuffer;
using retarget::GroupType;
using retarget::SlotKind;
using retarget::SlotType;
using retarget::VisitDType;


constexpr std::string_view kExpectFloat = R"(a number (or "NaN", "Infinity", "-Infinity"))";
constexpr std::string_view kExpectBool = "true or false";
constexpr std::array<std::string_view, 4> kLineKeys = {"t_ns", "reset", "state", "inputs"};
constexpr std::array<std::string_view, 4> kStateNames = {"running", "paused", "stopped", "unknown"};
constexpr std::array<std::string_view, 3> kFrameKeys = {"device_id", "joints", "sample_time_ns"};
constexpr std::array<std::string_view, 5> kJointKeys = {"name", "position", "velocity", "effort", "valid"};

// ---- reading ----

std::string DescribeJson(const json& value) {
  constexpr std::size_t kMaxShown = 40;
  switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "a list";
    case json::value_t::string: {
      std::string text = value.dump();
      if (text.size() > kMaxShown) text = text.substr(0, kMaxShown) + "...\"";
      return "the string " + text;
    }
    default: return value.dump();
  }
}

template <std::size_t N>
bool Contains(const std::array<std::string_view, N>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::optional<double> AsDouble(const json& value) {
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) {
    const std::string& text = value.get_ref<const std::string&>();
    if (text == kNaN) return std::numeric_limits<double>::quiet_NaN();
    if (text == kInfinity) return std::numeric_limits<double>::infinity();
    if (text == kNegativeInfinity) return -std::numeric_limits<double>::infinity();
  }
  return std::nullopt;
}

// An integer token, or a float token with an integral value ("must be integral", so 3.0 is 3).
std::optional<std::int64_t> AsInt64(const json& value) {
  if (value.is_number_unsigned()) {
    const auto unsigned_value = value.get<std::uint64_t>();
    if (unsigned_value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) return std::nullopt;
    return static_cast<std::int64_t>(unsigned_value);
  }
  if (value.is_number_integer()) return value.get<std::int64_t>();
  if (value.is_number_float()) {
    const double number = value.get<double>();
    constexpr double kTwoTo63 = 9223372036854775808.0;
    if (std::isfinite(number) && number == std::trunc(number) && number >= -kTwoTo63 && number < kTwoTo63) {
      return static_cast<std::int64_t>(number);
    }
  }
  return std::nullopt;
}

std::optional<bool> AsBool(const json& value) {
  if (value.is_boolean()) return value.get<bool>();
  if (std::optional<std::int64_t> number = AsInt64(value); number && (*number == 0 || *number == 1)) {
    return *number == 1;
  }
  return std::nullopt;
}

// Where a problem is: "<source>:<line>: leaf 'L' input 'I' slot 'S'<detail>: <message>". Kept as views so that
// the success path builds no strings.
struct Where {
  std::string_view source;
  std::size_t line = 0;
  std::string_view leaf;
  std::string_view input;
  std::string_view slot;

  [[noreturn]] void Fail(std::string_view detail, std::string_view message) const {
    std::string out = internal::Concat(source, ":", line, ": ");
    if (!leaf.empty()) out += internal::Concat("leaf '", leaf, "'");
    if (!input.empty()) out += internal::Concat(" input '", input, "'");
    if (!slot.empty()) out += internal::Concat(" slot '", slot, "'");
    out += detail;
    if (!leaf.empty() || !detail.empty()) out += ": ";
    out += message;
    throw Error(out);
  }
  [[noreturn]] void Expected(std::string_view detail, std::string_view expected, const json& got) const {
    Fail(detail, internal::Concat("expected ", expected, ", got ", DescribeJson(got)));
  }
};

// One element of an array slot, converted to the slot's dtype.
template <typename T>
bool ReadElement(const json& value, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    std::optional<double> number = AsDouble(value);
    if (!number) return false;
    if constexpr (std::is_same_v<T, float>) {
      // A finite double beyond float32 would silently become infinity.
      if (std::isfinite(*number) && std::abs(*number) > static_cast<double>(std::numeric_limits<float>::max())) {
        return false;
      }
    }
    out = static_cast<T>(*number);
    return true;
  } else {
    std::optional<std::int64_t> number = AsInt64(value);
    if (!number || *number < std::numeric_limits<T>::min() || *number > std::numeric_limits<T>::max()) return false;
    out = static_cast<T>(*number);
    return true;
  }
}

template <typename T>
std::string ExpectedElement() {
  if constexpr (std::is_same_v<T, float>) return internal::Concat(kExpectFloat, " within float32 range");
  else if constexpr (std::is_same_v<T, double>) return std::string(kExpectFloat);
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "an integer in [0, 255]";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "an integer in int32 range";
  else return "an integer";
}

std::string IndexDetail(std::span<const std::size_t> indices) {
  std::string out = " element ";
  for (std::size_t index : indices) out += internal::Concat("[", index, "]");
  return out;
}

template <typename T>
class ArrayReader {
 public:
  ArrayReader(const SlotType& slot, std::span<T> data, const Where& where)
      : shape_(slot.shape()), data_(data), where_(where), slot_(slot) {}

  void Read(const json& value) {
    if (shape_.empty()) {  // a 0-d array: one bare number
      if (!ReadElement(value, data_[0])) where_.Expected("", ExpectedElement<T>(), value);
      return;
    }
    if (!value.is_array()) where_.Expected("", internal::Concat("a list (", slot_.DescribeType(), ")"), value);
    // A list of all elements is accepted for any shape; for one dimension it is the nested form too.
    const bool flat = shape_.size() > 1 && value.size() == data_.size() && (value.empty() || !value[0].is_array());
    if (flat) {
      for (std::size_t i = 0; i < data_.size(); ++i) {
        if (!ReadElement(value[i], data_[i])) {
          where_.Expected(internal::Concat(" element ", i, " of the flat list"), ExpectedElement<T>(), value[i]);
        }
      }
      return;
    }
    indices_.clear();
    std::size_t next = 0;
    ReadLevel(value, 0, next);
  }

 private:
  void ReadLevel(const json& value, std::size_t dim, std::size_t& next) {
    const auto extent = static_cast<std::size_t>(shape_[dim]);
    if (!value.is_array() || value.size() != extent) {
      const std::string expected =
          dim == 0 ? internal::Concat("a list of ", extent, " (", slot_.DescribeType(), ", nested by shape, or a flat "
                                      "list of ", data_.size(), ")")
                   : internal::Concat("a list of ", extent);
      where_.Expected(dim == 0 ? std::string() : IndexDetail(indices_), expected, value);
    }
    for (std::size_t i = 0; i < extent; ++i) {
      indices_.push_back(i);
      if (dim + 1 == shape_.size()) {
        if (!ReadElement(value[i], data_[next])) where_.Expected(IndexDetail(indices_), ExpectedElement<T>(), value[i]);
        ++next;
      } else {
        ReadLevel(value[i], dim + 1, next);
      }
      indices_.pop_back();
    }
  }

  const std::vector<std::int64_t>& shape_;
  std::span<T> data_;
  const Where& where_;
  const SlotType& slot_;
  std::vector<std::size_t> indices_;
};

template <typename T>
void ReadArray(const json& value, GroupBuffer& buffer, std::size_t slot, const Where& where) {
  ArrayReader<T>(buffer.type().slot(slot), buffer.mutable_array<T>(slot), where).Read(value);
}

template <std::size_t N>
void RejectUnknownKeys(const json& object, const std::array<std::string_view, N>& keys, const Where& where,
                       std::string_view detail) {
  for (const auto& item : object.items()) {
    if (!Contains(keys, item.key())) {
      where.Fail(detail, internal::Concat("key '", item.key(), "' is unknown; expected one of ", FormatNameList(keys)));
    }
  }
}

double ReadDoubleKey(const json& object, std::string_view key, const Where& where, std::string_view detail) {
  const auto it = object.find(key);
  if (it == object.end()) where.Fail(detail, internal::Concat("key '", key, "' is missing; expected ", kExpectFloat));
  std::optional<double> number = AsDouble(*it);
  if (!number) where.Expected(internal::Concat(detail, " key '", key, "'"), kExpectFloat, *it);
  return *number;
}

void ReadJointStateFrame(const json& value, JointStateFrame& frame, std::int64_t t_ns, const Where& where) {
  if (!value.is_object()) {
    where.Expected("", R"(a joint-state frame {"device_id": ..., "joints": [...]})", value);
  }
  RejectUnknownKeys(value, kFrameKeys, where, "");
  const auto device_id = value.find("device_id");
  if (device_id == value.end()) where.Fail("", "key 'device_id' is missing; expected a string");
  if (!device_id->is_string()) where.Expected(" key 'device_id'", "a string", *device_id);
  frame.device_id = device_id->get_ref<const std::string&>();

  const auto joints = value.find("joints");
  if (joints == value.end()) where.Fail("", "key 'joints' is missing; expected a list of joints");
  if (!joints->is_array()) where.Expected(" key 'joints'", "a list of joints", *joints);
  if (joints->size() > kMaxJointsPerFrame) {
    where.Fail(" key 'joints'", internal::Concat(joints->size(), " joints; a frame holds at most ",
                                                 kMaxJointsPerFrame));
  }
  frame.joints.resize(joints->size());  // within capacity after the first frames: no allocation
  for (std::size_t j = 0; j < joints->size(); ++j) {
    const json& joint = (*joints)[j];
    // Built only when a joint is malformed; the success path stays allocation-free after warm-up.
    auto detail = [j] { return internal::Concat(" joints[", j, "]"); };
    if (!joint.is_object()) {
      where.Expected(detail(), R"(a joint {"name": ..., "position": ...})", joint);
    }
    for (const auto& item : joint.items()) {
      if (!Contains(kJointKeys, item.key())) {
        where.Fail(detail(), internal::Concat("key '", item.key(), "' is unknown; expected one of ",
                                              FormatNameList(kJointKeys)));
      }
    }
    JointSample& sample = frame.joints[j];
    const auto name = joint.find("name");
    if (name == joint.end()) where.Fail(detail(), "key 'name' is missing; expected a string");
    if (!name->is_string()) where.Expected(detail() + " key 'name'", "a string", *name);
    sample.name = name->get_ref<const std::string&>();
    sample.position = ReadDoubleKey(joint, "position", where, detail());
    sample.has_velocity = joint.contains("velocity");
    sample.velocity = sample.has_velocity ? ReadDoubleKey(joint, "velocity", where, detail()) : 0.0;
    sample.has_effort = joint.contains("effort");
    sample.effort = sample.has_effort ? ReadDoubleKey(joint, "effort", where, detail()) : 0.0;
    sample.valid = true;
    if (const auto valid = joint.find("valid"); valid != joint.end()) {
      if (!valid->is_boolean()) where.Expected(detail() + " key 'valid'", kExpectBool, *valid);
      sample.valid = valid->get<bool>();
    }
  }

  // A name given twice would say two things about one joint (the engine would take the last): refused. Sorted
  // views make the check O(n log n); the scratch is reused from line to line.
  static thread_local std::vector<std::string_view> names;
  names.clear();
  for (const JointSample& sample : frame.joints) names.push_back(sample.name);
  std::sort(names.begin(), names.end());
  if (const auto repeated = std::adjacent_find(names.begin(), names.end()); repeated != names.end()) {
    where.Fail(" key 'joints'", internal::Concat("joint '", *repeated, "' is given twice in one frame"));
  }

  frame.sample_time_ns = t_ns;
  frame.arrival_time_ns = t_ns;
  if (const auto sample_time = value.find("sample_time_ns"); sample_time != value.end()) {
    std::optional<std::int64_t> ns = AsInt64(*sample_time);
    if (!ns) where.Expected(" key 'sample_time_ns'", "an integer", *sample_time);
    frame.sample_time_ns = *ns;
  }
}

void ReadSlot(const json& value, GroupBuffer& buffer, std::size_t slot, std::int64_t t_ns, const Where& where) {
  const SlotType& type = buffer.type().slot(slot);
  switch (type.kind()) {
    case SlotKind::kFloat: {
      std::optional<double> number = AsDouble(value);
      if (!number) where.Expected("", kExpectFloat, value);
      buffer.set_float(slot, *number);
      return;
    }
    case SlotKind::kInt: {
      std::optional<std::int64_t> number = AsInt64(value);
      if (!number) where.Expected("", "an integer", value);
      buffer.set_int(slot, *number);
      return;
    }
    case SlotKind::kBool: {
      std::optional<bool> flag = AsBool(value);
      if (!flag) where.Expected("", "true or false (or 0 or 1)", value);
      buffer.set_bool(slot, *flag);
      return;
    }
    case SlotKind::kArray:
      VisitDType(type.dtype(), [&]<class T>(std::type_identity<T>) { ReadArray<T>(value, buffer, slot, where); });
      return;
    case SlotKind::kJointStateFrame:
      ReadJointStateFrame(value, buffer.mutable_joint_state(slot), t_ns, where);
      return;
  }
  TB_DEMAND(false);
}

bool IsJointStateFrameGroup(const GroupType& type) {
  return type.size() == 1 && type.slot(0).kind() == SlotKind::kJointStateFrame;
}

void ReadGroup(const json& value, GroupBuffer& buffer, std::int64_t t_ns, Where where) {
  const GroupType& type = buffer.type();
  if (IsJointStateFrameGroup(type)) {  // the frame itself stands for its one-slot group
    ReadJointStateFrame(value, buffer.mutable_joint_state(0), t_ns, where);
    buffer.set_present();
    return;
  }
  if (!value.is_object()) {
    where.Expected("", internal::Concat("an object of slot name to value (", type.Describe(), ") or null"), value);
  }
  for (const auto& item : value.items()) {
    if (!type.FindSlot(item.key())) {
      where.Fail("", internal::Concat("slot '", item.key(), "' is unknown; the slots are ",
                                      FormatNameList(type.SlotNames())));
    }
  }
  for (std::size_t slot = 0; slot < type.size(); ++slot) {
    const std::string& name = type.slot(slot).name();
    const auto it = value.find(name);
    if (it == value.end()) {
      where.Fail("", internal::Concat("slot '", name, "' is missing; expected ", type.slot(slot).DescribeType()));
    }
    Where slot_where = where;
    slot_where.slot = name;
    ReadSlot(*it, buffer, slot, t_ns, slot_where);
  }
  buffer.set_present();  // also for a group without slots
}

// nlohmann's messages start with "[json.exception.parse_error.101] parse error at line 1, "; the line is ours.
std::string JsonErrorMessage(const json::exception& e) {
  std::string_view text = e.what();
  if (const std::size_t end = text.find("] "); text.starts_with("[json.exception.") && end != std::string_view::npos) {
    text.remove_prefix(end + 2);
  }
  constexpr std::string_view kLinePrefix = "parse error at line 1, ";
  if (text.starts_with(kLinePrefix)) {
    text.remove_prefix(kLinePrefix.size());
    return internal::Concat("invalid JSON at ", text);
  }
  return internal::Concat("invalid JSON: ", text);
}

}  // namespace

// Finds a key given twice in one JSON object, in one linear pass of nlohmann's SAX parser. JSON allows repeated keys
// and nlohmann's DOM keeps the last; a frame must not say two things, so they are rejected. (Not a parser callback:
// nlohmann's callback parser rescans the parent of every closed object, which is quadratic in a long list.)
class FrameReader::RepeatedKeyFinder : public nlohmann::json_sax<nlohmann::json> {
 public:
  /// The repeated key, if any, of the last Scan.
  const std::optional<std::string>& repeated() const { return repeated_; }

  /// Scans `text`; false if it is not valid JSON (the DOM parse reports why).
  bool Scan(std::string_view text) {
    depth_ = 0;
    repeated_.reset();
    return json::sax_parse(text.begin(), text.end(), this) || repeated_.has_value();
  }

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override {
    if (depth_ == keys_.size()) keys_.emplace_back();
    keys_[depth_++].clear();  // a set per open object, its buckets reused from line to line
    return true;
  }
  bool key(string_t& key) override {
    if (keys_[depth_ - 1].insert(key).second) return true;
    repeated_ = key;
    return false;  // stops the scan
  }
  bool end_object() override {
    --depth_;
    return true;
  }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  std::vector<std::unordered_set<std::string>> keys_;
  std::size_t depth_ = 0;
  std::optional<std::string> repeated_;
};

// ---- FrameReader ----

FrameReader::FrameReader(retarget::Graph& graph, std::string source_name)
    : graph_(&graph), source_(std::move(source_name)), repeated_keys_(std::make_unique<RepeatedKeyFinder>()) {
  const std::vector<retarget::Graph::LeafInput>& leaf_inputs = graph.leaf_inputs();
  for (std::size_t i = 0; i < leaf_inputs.size(); ++i) {
    const retarget::Graph::LeafInput& leaf_input = leaf_inputs[i];
    if (leaves_.empty() || leaves_.back().node != leaf_input.node) {
      leaves_.push_back(Leaf{leaf_input.node, {}});
      leaf_names_.push_back(leaf_input.node);
    }
    leaves_.back().inputs.push_back(Input{leaf_input.input, retarget::LeafInputId{i}, leaf_input.spec});
  }
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    const std::string& name = graph.node(i).name();
    if (std::find(leaf_names_.begin(), leaf_names_.end(), name) == leaf_names_.end()) non_leaf_names_.push_back(name);
  }
}

FrameReader::~FrameReader() = default;

retarget::ComputeContext FrameReader::ReadLine(std::string_view line, std::size_t line_number) {
  const Where where{source_, line_number, {}, {}, {}};
  for (const Leaf& leaf : leaves_) {
    for (const Input& input : leaf.inputs) graph_->leaf_input(input.id).set_absent();
  }
  if (line.size() > kMaxFrameLineBytes) {
    where.Fail("", internal::Concat("the line is ", line.size(), " bytes; a frame line holds at most ",
                                    kMaxFrameLineBytes));
  }
  if (std::all_of(line.begin(), line.end(), [](char c) { return c == ' ' || c == '\t' || c == '\r'; })) {
    where.Fail("", "empty line; expected a JSON object (one frame per line)");
  }

  repeated_keys_->Scan(line);
  if (repeated_keys_->repeated()) {
    where.Fail("", internal::Concat("key '", *repeated_keys_->repeated(), "' is given twice in one object"));
  }
  json document;
  try {
    document = json::parse(line.begin(), line.end());
  } catch (const json::exception& e) {
    where.Fail("", JsonErrorMessage(e));
  }

  if (!document.is_object()) where.Expected("", "a JSON object", document);
  RejectUnknownKeys(document, kLineKeys, where, "");

  const auto t_ns_value = document.find("t_ns");
  if (t_ns_value == document.end()) where.Fail("", "key 't_ns' is missing; expected an integer (the frame time, ns)");
  std::optional<std::int64_t> t_ns = AsInt64(*t_ns_value);
  if (!t_ns) where.Expected("key 't_ns'", "an integer (the frame time, ns)", *t_ns_value);
  // The graph's clock: a repeated or earlier time would make every rate and filter divide by zero or run backwards.
  if (last_t_ns_ && *t_ns <= *last_t_ns_) {
    where.Fail("key 't_ns'", internal::Concat(*t_ns, " is not after the previous frame's ", *last_t_ns_,
                                              "; frame times must increase"));
  }

  retarget::ComputeContext context;
  context.graph_time = retarget::GraphTime{*t_ns, *t_ns};
  context.execution_state = retarget::ExecutionState::kRunning;
  if (const auto reset = document.find("reset"); reset != document.end()) {
    if (!reset->is_boolean()) where.Expected("key 'reset'", kExpectBool, *reset);
    context.reset = reset->get<bool>();
  }
  if (const auto state = document.find("state"); state != document.end()) {
    std::optional<retarget::ExecutionState> parsed;
    if (state->is_string()) parsed = retarget::ParseExecutionState(state->get_ref<const std::string&>());
    if (!parsed) where.Expected("key 'state'", internal::Concat("one of ", FormatNameList(kStateNames)), *state);
    context.execution_state = *parsed;
  }

  if (const auto inputs = document.find("inputs"); inputs != document.end()) {
    if (!inputs->is_object()) {
      where.Expected("key 'inputs'", "an object of leaf node id to {input name: value or null}", *inputs);
    }
    for (const auto& item : inputs->items()) {
      const std::string& node = item.key();
      auto leaf = std::find_if(leaves_.begin(), leaves_.end(), [&node](const Leaf& l) { return l.node == node; });
      if (leaf == leaves_.end()) {
        const bool connected =
            std::find(non_leaf_names_.begin(), non_leaf_names_.end(), node) != non_leaf_names_.end();
        where.Fail("key 'inputs'", internal::Concat(connected ? "node '" : "unknown leaf node '", node,
                                                    connected ? "' takes no external inputs (it is not a leaf)" : "'",
                                                    "; the leaf nodes are ", FormatNameList(leaf_names_)));
      }
      Where leaf_where = where;
      leaf_where.leaf = leaf->node;
      if (!item.value().is_object()) {
        leaf_where.Expected("", "an object of input name to value or null", item.value());
      }
      for (const auto& given : item.value().items()) {
        const std::string& input_name = given.key();
        auto input = std::find_if(leaf->inputs.begin(), leaf->inputs.end(),
                                  [&input_name](const Input& in) { return in.name == input_name; });
        if (input == leaf->inputs.end()) {
          std::vector<std::string> names;
          for (const Input& in : leaf->inputs) names.push_back(in.name);
          leaf_where.Fail("", internal::Concat("unknown input '", input_name, "'; its inputs are ",
                                               FormatNameList(names)));
        }
        if (given.value().is_null()) continue;  // absent
        Where input_where = leaf_where;
        input_where.input = input->name;
        ReadGroup(given.value(), graph_->leaf_input(input->id), *t_ns, input_where);
      }
    }
  }

  for (const Leaf& leaf : leaves_) {
    for (const Input& input : leaf.inputs) {
      if (!input.spec->optional && !graph_->leaf_input(input.id).present()) {
        Where input_where = where;
        input_where.leaf = leaf.node;
        input_where.input = input.name;
        input_where.Fail("", internal::Concat("is required every frame but is missing or null; expected ",
                                              input.spec->type.Describe()));
      }
    }
  }
  last_t_ns_ = *t_ns;  // only a line read whole counts
  return context;
}

}  // namespace tb::pipeline
