#include "retarget/pipeline/pipeline_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "retarget/core/error.h"

namespace tb::pipeline {
namespace {

// Thrown for problems this file has already located (file, line, node). The loader re-throws it unchanged and
// prefixes the location only to other exceptions (from node constructors and the GraphBuilder). Callers see a
// tb::Error; the type itself stays private.
class LocatedError : public Error {
 public:
  explicit LocatedError(const std::string& message) : Error(message) {}
};

// Messages are one line, so that a driving tool can read them and `file:line:` stays at the start.
std::string OneLine(std::string_view text) {
  std::string out(text);
  std::replace(out.begin(), out.end(), '\n', ' ');
  return out;
}

// yaml-cpp marks are 0-based and -1 for nodes that are not in the text.
int LineOf(const YAML::Node& node, int fallback) {
  if (!node.IsDefined()) return fallback;
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : fallback;
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Scalar: break;
  }
  constexpr std::size_t kMaxShown = 40;
  std::string text = node.Scalar();
  if (text.size() > kMaxShown) text = text.substr(0, kMaxShown) + "...";
  return (node.Tag() == "!" ? "the quoted string '" : "'") + OneLine(text) + "'";
}

// A scalar written without quotes (or with an explicit core-schema tag): only those can be numbers or bools, so
// that "1.5" in a JSON file stays a string, as JSON means it.
bool IsPlainScalar(const YAML::Node& node) { return node.IsScalar() && node.Tag() != "!"; }

std::optional<double> ParseNumber(const YAML::Node& node) {
  if (!IsPlainScalar(node)) return std::nullopt;
  std::string_view text = node.Scalar();
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);  // YAML allows +1.5; from_chars does not
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  // from_chars also reads "nan" and "inf"; a non-finite coefficient in a configuration is always a mistake.
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<bool> ParseBool(const YAML::Node& node) {
  if (!IsPlainScalar(node)) return std::nullopt;
  const std::string& text = node.Scalar();
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

// The location prefix of every message: "<file>:<line>: " plus "node '<id>': " when a node is concerned.
struct Where {
  std::string source;
  std::string node;  // empty outside a node

  std::string At(int line) const {
    std::string out = source + ":" + std::to_string(line) + ": ";
    if (!node.empty()) out += "node '" + node + "': ";
    return out;
  }
  [[noreturn]] void Fail(int line, std::string_view message) const {
    throw LocatedError(At(line) + OneLine(message));
  }
};

// One key of a mapping with the nodes of its key and value (for their lines).
struct Entry {
  std::string key;
  YAML::Node key_node;
  YAML::Node value;
};

// The entries of a mapping, in file order, after rejecting non-string and repeated keys. `what` names the keys in
// messages ("config key", "key", "input") and `prefix` is put before each key ("inputs[0].").
std::vector<Entry> MapEntries(const YAML::Node& map, const Where& where, std::string_view what,
                              std::string_view prefix = {}) {
  std::vector<Entry> entries;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const int line = LineOf(it->first, LineOf(map, 1));
    if (!it->first.IsScalar()) where.Fail(line, internal::Concat(what, "s must be strings, got ", Describe(it->first)));
    const std::string& key = it->first.Scalar();
    for (const Entry& earlier : entries) {
      if (earlier.key == key) {
        where.Fail(line, internal::Concat(what, " '", prefix, key, "' is given twice (first at line ",
                                          LineOf(earlier.key_node, line), ")"));
      }
    }
    entries.push_back(Entry{key, it->first, it->second});
  }
  return entries;
}

const Entry* FindEntry(const std::vector<Entry>& entries, std::string_view key) {
  for (const Entry& entry : entries) {
    if (entry.key == key) return &entry;
  }
  return nullptr;
}

// Reads a mapping whose keys are fixed by the format (the document, a node entry).
class FixedMap {
 public:
  FixedMap(const YAML::Node& map, Where where)
      : where_(std::move(where)), line_(LineOf(map, 1)), entries_(MapEntries(map, where_, "key")) {}

  void RejectUnknownKeys(const std::vector<std::string>& keys) const {
    for (const Entry& entry : entries_) {
      if (std::find(keys.begin(), keys.end(), entry.key) == keys.end()) {
        where_.Fail(LineOf(entry.key_node, line_),
                    internal::Concat("key '", entry.key, "' is unknown; expected one of ", FormatNameList(keys)));
      }
    }
  }

  // Nullable: the entry of `key`, treating a null value as not given.
  const Entry* Find(std::string_view key) const {
    const Entry* entry = FindEntry(entries_, key);
    return entry != nullptr && !entry->value.IsNull() ? entry : nullptr;
  }
  // Nullable: the entry of `key`, null value or not.
  const Entry* FindAny(std::string_view key) const { return FindEntry(entries_, key); }

  const Entry& Require(std::string_view key, std::string_view expected) const {
    const Entry* entry = Find(key);
    if (entry == nullptr) where_.Fail(line_, internal::Concat("key '", key, "' is missing; expected ", expected));
    return *entry;
  }
  std::string RequireString(std::string_view key) const {
    const Entry& entry = Require(key, "a string");
    if (!entry.value.IsScalar()) {
      where_.Fail(LineOf(entry.value, line_),
                  internal::Concat("key '", key, "': expected a string, got ", Describe(entry.value)));
    }
    return entry.value.Scalar();
  }

  const Where& where() const { return where_; }
  void set_node(std::string id) { where_.node = std::move(id); }
  int line() const { return line_; }

 private:
  Where where_;
  int line_;
  std::vector<Entry> entries_;
};

// Reads `[node id, output name]`; `what` is "input 'joints'" or "output 'action'".
std::pair<std::string, std::string> ReadSelector(const YAML::Node& value, int fallback_line, const Where& where,
                                                 std::string_view what) {
  const int line = LineOf(value, fallback_line);
  const bool ok = value.IsSequence() && value.size() == 2 && value[0].IsScalar() && value[1].IsScalar();
  if (!ok) {
    where.Fail(line, internal::Concat(what, ": expected [node id, output name], got ", Describe(value)));
  }
  return {value[0].Scalar(), value[1].Scalar()};
}

// ---- ConfigReader state ----

// The part of a reader that outlives it: the loader checks the unknown keys after the factory has returned, and
// the readers GetObjectList makes are owned by the factory.
struct ConfigState {
  int line = 1;        // of the mapping, or of the node entry when there is no `config:`
  std::string prefix;  // "" for the top level, "inputs[0]." for an element of a list of objects
  std::vector<Entry> entries;  // they hold the YAML nodes, so the document lives as long as a reader
  std::vector<std::string> known;  // declared or asked for, in that order
  std::vector<std::shared_ptr<ConfigState>> children;
};

}  // namespace

struct ConfigReader::Impl {
  Where where;
  std::shared_ptr<ConfigState> state;

  std::string Name(std::string_view key) const { return state->prefix + std::string(key); }

  void Know(std::string_view key) {
    if (std::find(state->known.begin(), state->known.end(), key) == state->known.end()) state->known.emplace_back(key);
  }

  // Nullable: the entry of `key` with a non-null value.
  const Entry* Find(std::string_view key) {
    Know(key);
    const Entry* entry = FindEntry(state->entries, key);
    return entry != nullptr && !entry->value.IsNull() ? entry : nullptr;
  }

  const Entry& Require(std::string_view key, std::string_view expected) {
    const Entry* entry = Find(key);
    if (entry == nullptr) {
      const Entry* null_entry = FindEntry(state->entries, key);
      if (null_entry != nullptr) {
        where.Fail(LineOf(null_entry->key_node, state->line),
                   internal::Concat("config key '", Name(key), "' has no value; expected ", expected));
      }
      where.Fail(state->line, internal::Concat("config key '", Name(key), "' is missing; expected ", expected));
    }
    return *entry;
  }

  [[noreturn]] void FailValue(const Entry& entry, const YAML::Node& value, std::string_view expected,
                              std::string_view element = {}) const {
    where.Fail(LineOf(value, LineOf(entry.key_node, state->line)),
               internal::Concat("config key '", Name(entry.key), "'", element, ": expected ", expected, ", got ",
                                Describe(value)));
  }

  std::string String(const Entry& entry) const {
    if (!entry.value.IsScalar()) FailValue(entry, entry.value, "a string");
    return entry.value.Scalar();
  }
  std::vector<std::string> StringList(const Entry& entry) const {
    if (!entry.value.IsSequence()) FailValue(entry, entry.value, "a list of strings");
    std::vector<std::string> out;
    out.reserve(entry.value.size());
    for (std::size_t i = 0; i < entry.value.size(); ++i) {
      const YAML::Node item = entry.value[i];
      if (!item.IsScalar()) FailValue(entry, item, "a string", internal::Concat(" element ", i));
      out.push_back(item.Scalar());
    }
    return out;
  }
  double Double(const Entry& entry) const {
    std::optional<double> value = ParseNumber(entry.value);
    if (!value) FailValue(entry, entry.value, "a finite number");
    return *value;
  }
  bool Bool(const Entry& entry) const {
    std::optional<bool> value = ParseBool(entry.value);
    if (!value) FailValue(entry, entry.value, "true or false");
    return *value;
  }
  template <typename Value, typename Convert>
  std::vector<std::pair<std::string, Value>> Map(const Entry& entry, std::string_view expected, Convert convert) const {
    if (!entry.value.IsMap()) FailValue(entry, entry.value, internal::Concat("a mapping of string to ", expected));
    std::vector<std::pair<std::string, Value>> out;
    for (const Entry& item :
         MapEntries(entry.value, where, internal::Concat("config key '", Name(entry.key), "': key"))) {
      std::optional<Value> value = convert(item.value);
      if (!value) FailValue(entry, item.value, expected, internal::Concat(" key '", item.key, "'"));
      out.emplace_back(item.key, std::move(*value));
    }
    return out;
  }
  std::string Choice(const Entry& entry, std::initializer_list<std::string_view> choices) const {
    std::string value = String(entry);
    if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
      FailValue(entry, entry.value, internal::Concat("one of ", FormatNameList(choices)));
    }
    return value;
  }
};

namespace {

std::shared_ptr<ConfigState> MakeConfigState(const YAML::Node& map, int line, std::string prefix, const Where& where) {
  auto state = std::make_shared<ConfigState>();
  state->line = line;
  state->prefix = std::move(prefix);
  if (map.IsDefined() && map.IsMap()) {
    state->entries = MapEntries(map, where, "config key", state->prefix);
  }
  return state;
}

void CheckKeysUsed(const ConfigState& state, const Where& where) {
  for (const Entry& entry : state.entries) {
    if (std::find(state.known.begin(), state.known.end(), entry.key) == state.known.end()) {
      where.Fail(LineOf(entry.key_node, state.line),
                 internal::Concat("config key '", state.prefix, entry.key, "' is unknown; expected one of ",
                                  FormatNameList(state.known)));
    }
  }
  for (const std::shared_ptr<ConfigState>& child : state.children) CheckKeysUsed(*child, where);
}

}  // namespace

ConfigReader::ConfigReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigReader::~ConfigReader() = default;
ConfigReader::ConfigReader(ConfigReader&&) noexcept = default;
ConfigReader& ConfigReader::operator=(ConfigReader&&) noexcept = default;

void ConfigReader::ExpectKeys(std::initializer_list<std::string_view> keys) {
  for (std::string_view key : keys) impl_->Know(key);
  for (const Entry& entry : impl_->state->entries) {
    if (std::find(keys.begin(), keys.end(), entry.key) == keys.end()) {
      impl_->where.Fail(LineOf(entry.key_node, impl_->state->line),
                        internal::Concat("config key '", impl_->Name(entry.key), "' is unknown; expected one of ",
                                         FormatNameList(keys)));
    }
  }
}

bool ConfigReader::Has(std::string_view key) { return impl_->Find(key) != nullptr; }

std::string ConfigReader::GetString(std::string_view key) { return impl_->String(impl_->Require(key, "a string")); }

std::optional<std::string> ConfigReader::GetOptionalString(std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->String(*entry);
}

std::optional<std::string> ConfigReader::GetOptionalPath(std::string_view key) {
  std::optional<std::string> value = GetOptionalString(key);
  if (!value || std::filesystem::path(*value).is_absolute()) return value;
  return (std::filesystem::path(impl_->where.source).parent_path() / *value).lexically_normal().string();
}

std::string ConfigReader::GetChoice(std::string_view key, std::initializer_list<std::string_view> choices) {
  return impl_->Choice(impl_->Require(key, internal::Concat("one of ", FormatNameList(choices))), choices);
}

std::optional<std::string> ConfigReader::GetOptionalChoice(std::string_view key,
                                                            std::initializer_list<std::string_view> choices) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->Choice(*entry, choices);
}

std::vector<std::string> ConfigReader::GetStringList(std::string_view key) {
  return impl_->StringList(impl_->Require(key, "a list of strings"));
}

std::optional<std::vector<std::string>> ConfigReader::GetOptionalStringList(std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->StringList(*entry);
}

double ConfigReader::GetDouble(std::string_view key) { return impl_->Double(impl_->Require(key, "a finite number")); }

std::optional<double> ConfigReader::GetOptionalDouble(std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->Double(*entry);
}

bool ConfigReader::GetBool(std::string_view key) { return impl_->Bool(impl_->Require(key, "true or false")); }

std::optional<bool> ConfigReader::GetOptionalBool(std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->Bool(*entry);
}

namespace {
std::optional<std::string> ScalarString(const YAML::Node& node) {
  if (!node.IsScalar()) return std::nullopt;
  return node.Scalar();
}
}  // namespace

std::vector<std::pair<std::string, std::string>> ConfigReader::GetStringMap(std::string_view key) {
  return impl_->Map<std::string>(impl_->Require(key, "a mapping of string to string"), "a string", ScalarString);
}

std::optional<std::vector<std::pair<std::string, std::string>>> ConfigReader::GetOptionalStringMap(
    std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->Map<std::string>(*entry, "a string", ScalarString);
}

std::vector<std::pair<std::string, double>> ConfigReader::GetDoubleMap(std::string_view key) {
  return impl_->Map<double>(impl_->Require(key, "a mapping of string to number"), "a finite number", ParseNumber);
}

std::optional<std::vector<std::pair<std::string, double>>> ConfigReader::GetOptionalDoubleMap(std::string_view key) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  return impl_->Map<double>(*entry, "a finite number", ParseNumber);
}

std::vector<ConfigReader> ConfigReader::GetObjectList(std::string_view key) {
  const Entry& entry = impl_->Require(key, "a list of mappings");
  if (!entry.value.IsSequence()) impl_->FailValue(entry, entry.value, "a list of mappings");
  std::vector<ConfigReader> out;
  out.reserve(entry.value.size());
  for (std::size_t i = 0; i < entry.value.size(); ++i) {
    const YAML::Node item = entry.value[i];
    if (!item.IsMap()) impl_->FailValue(entry, item, "a mapping", internal::Concat(" element ", i));
    auto impl = std::make_unique<Impl>();
    impl->where = impl_->where;
    impl->state = MakeConfigState(item, LineOf(item, LineOf(entry.key_node, impl_->state->line)),
                                  internal::Concat(impl_->Name(key), "[", i, "]."), impl_->where);
    impl_->state->children.push_back(impl->state);
    out.emplace_back(std::move(impl));
  }
  return out;
}

void ConfigReader::Fail(std::string_view key, std::string_view message) const {
  const Entry* entry = FindEntry(impl_->state->entries, key);
  const int line = entry != nullptr ? LineOf(entry->key_node, impl_->state->line) : impl_->state->line;
  impl_->where.Fail(line, internal::Concat("config key '", impl_->Name(key), "': ", message));
}

void ConfigReader::Fail(std::string_view message) const { impl_->where.Fail(impl_->state->line, message); }

std::string ConfigReader::Location() const { return impl_->where.At(impl_->state->line); }

void ConfigReader::CheckAllKeysUsed() const { CheckKeysUsed(*impl_->state, impl_->where); }

// ---- the loader ----

namespace {

constexpr std::string_view kSelectorHint = "a mapping of input name to [node id, output name]";

struct NodeEntry {
  std::string id;
  int line = 1;
  const Entry* inputs = nullptr;  // Nullable: the `inputs:` entry; absent for a leaf
  std::size_t builder_index = 0;
  std::vector<std::size_t> feeds;  // indices (into the node list) of the nodes this one reads
};

class Loader {
 public:
  Loader(std::string_view source, const NodeRegistry& registry) : registry_(registry) { where_.source = source; }

  retarget::Graph Load(std::string_view text) {
    YAML::Node root = Parse(text);
    if (!root.IsDefined() || root.IsNull()) {
      where_.Fail(1, "the pipeline is empty; expected a mapping with keys [nodes, outputs]");
    }
    if (!root.IsMap()) {
      where_.Fail(LineOf(root, 1),
                  internal::Concat("expected a mapping with keys [nodes, outputs], got ", Describe(root)));
    }
    FixedMap document(root, where_);
    document.RejectUnknownKeys({"nodes", "outputs"});
    const Entry& nodes = document.Require("nodes", "a list of nodes");
    const Entry& outputs = document.Require("outputs", "a mapping of output name to [node id, output name]");

    ReadNodes(nodes);
    for (std::size_t i = 0; i < nodes_.size(); ++i) ConnectNode(i);
    retarget::OutputCombiner combiner = ReadOutputs(outputs);
    CheckEveryNodeFeedsAnOutput();

    const int outputs_line = LineOf(outputs.key_node, 1);
    try {
      return std::move(builder_).Build(combiner);
    } catch (const std::exception& e) {
      where_.Fail(outputs_line, e.what());
    }
  }

 private:
  YAML::Node Parse(std::string_view text) {
    try {
      std::vector<YAML::Node> documents = YAML::LoadAll(std::string(text));
      if (documents.empty()) return YAML::Node();
      if (documents.size() > 1) {
        where_.Fail(LineOf(documents[1], 1),
                    internal::Concat("expected one YAML document, found ", documents.size()));
      }
      return documents[0];
    } catch (const YAML::Exception& e) {
      const int line = e.mark.line >= 0 ? e.mark.line + 1 : 1;
      where_.Fail(line, internal::Concat("YAML syntax error at column ", e.mark.column + 1, ": ", e.msg));
    }
  }

  void ReadNodes(const Entry& nodes) {
    const int list_line = LineOf(nodes.value, LineOf(nodes.key_node, 1));
    if (!nodes.value.IsSequence() || nodes.value.size() == 0) {
      where_.Fail(list_line, internal::Concat("key 'nodes': expected a non-empty list of nodes, got ",
                                              nodes.value.IsSequence() ? "an empty list" : Describe(nodes.value)));
    }
    // The maps keep the YAML nodes that NodeEntry::inputs points into alive until the graph is connected.
    node_maps_.reserve(nodes.value.size());
    for (std::size_t i = 0; i < nodes.value.size(); ++i) {
      const YAML::Node item = nodes.value[i];
      const int line = LineOf(item, list_line);
      if (!item.IsMap()) {
        where_.Fail(line, internal::Concat("nodes[", i, "]: expected a mapping with keys [id, kind, config, inputs], "
                                           "got ", Describe(item)));
      }
      node_maps_.push_back(std::make_unique<FixedMap>(item, where_));
      FixedMap& map = *node_maps_.back();
      NodeEntry entry;
      entry.id = map.RequireString("id");
      entry.line = map.line();
      if (entry.id.empty()) where_.Fail(LineOf(map.Find("id")->value, line), "key 'id': the node id is empty");
      map.set_node(entry.id);
      for (const NodeEntry& earlier : nodes_) {
        if (earlier.id == entry.id) {
          map.where().Fail(line, internal::Concat("the id is used twice (first at line ", earlier.line, ")"));
        }
      }
      map.RejectUnknownKeys({"id", "kind", "config", "inputs"});
      entry.inputs = map.FindAny("inputs");
      const std::string kind = map.RequireString("kind");
      const NodeFactory* factory = registry_.Find(kind);
      if (factory == nullptr) {
        map.where().Fail(LineOf(map.Find("kind")->value, line), internal::Concat("unknown kind '", kind,
                                                                                 "'; the kinds are ",
                                                                                 FormatNameList(registry_.Kinds())));
      }
      entry.builder_index = MakeNode(*factory, kind, map);
      nodes_.push_back(std::move(entry));
    }
  }

  std::size_t MakeNode(const NodeFactory& factory, const std::string& kind, const FixedMap& map) {
    const Where& node_where = map.where();
    const Entry* config = map.Find("config");
    if (config != nullptr && !config->value.IsMap()) {
      node_where.Fail(LineOf(config->value, map.line()),
                      internal::Concat("key 'config': expected a mapping, got ", Describe(config->value)));
    }
    auto impl = std::make_unique<ConfigReader::Impl>();
    impl->where = node_where;
    impl->state = config != nullptr ? MakeConfigState(config->value, LineOf(config->value, map.line()), "", node_where)
                                    : MakeConfigState(YAML::Node(), map.line(), "", node_where);
    ConfigReader reader(std::move(impl));
    std::unique_ptr<retarget::Node> node;
    try {
      node = factory(node_where.node, reader);
    } catch (const LocatedError&) {
      throw;
    } catch (const std::exception& e) {
      node_where.Fail(map.line(), e.what());
    }
    reader.CheckAllKeysUsed();
    if (node == nullptr) node_where.Fail(map.line(), internal::Concat("the factory of kind '", kind, "' made no node"));
    if (node->name() != node_where.node) {
      node_where.Fail(map.line(), internal::Concat("the factory of kind '", kind, "' made a node named '",
                                                   node->name(), "'; it must use the id it is given"));
    }
    try {
      return builder_.Add(std::move(node)).index();
    } catch (const std::exception& e) {
      node_where.Fail(map.line(), e.what());
    }
  }

  // The node list index of `id`, or a message listing the ids.
  std::size_t FindNode(const std::string& id, int line, const Where& where, std::string_view what) const {
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (nodes_[i].id == id) return i;
    }
    std::vector<std::string> ids;
    for (const NodeEntry& entry : nodes_) ids.push_back(entry.id);
    where.Fail(line, internal::Concat(what, ": unknown node '", id, "'; the nodes are ", FormatNameList(ids)));
  }

  retarget::OutputSelector Select(const YAML::Node& value, int fallback_line, const Where& where,
                                  std::string_view what, std::size_t* node_index) {
    const auto [id, output] = ReadSelector(value, fallback_line, where, what);
    const int line = LineOf(value, fallback_line);
    const std::size_t index = FindNode(id, line, where, what);
    const retarget::Node& source = builder_.node(nodes_[index].builder_index);
    if (!source.FindOutput(output)) {
      where.Fail(line, internal::Concat(what, ": node '", id, "' (", source.kind(), ") has no output '", output,
                                        "'; its outputs are ", FormatNameList(source.OutputNames())));
    }
    *node_index = index;
    return retarget::NodeHandle(&builder_, nodes_[index].builder_index).Output(output);
  }

  void ConnectNode(std::size_t index) {
    NodeEntry& entry = nodes_[index];
    if (entry.inputs == nullptr) return;  // a leaf
    const Where where{where_.source, entry.id};
    const int inputs_line = LineOf(entry.inputs->key_node, entry.line);
    if (!entry.inputs->value.IsMap()) {
      where.Fail(LineOf(entry.inputs->value, inputs_line),
                 internal::Concat("key 'inputs': expected ", kSelectorHint, ", got ", Describe(entry.inputs->value)));
    }
    retarget::NodeHandle target(&builder_, entry.builder_index);
    const retarget::Node& node = target.node();
    retarget::Connections connections;
    for (const Entry& input : MapEntries(entry.inputs->value, where, "input")) {
      const int line = LineOf(input.key_node, inputs_line);
      const std::string what = internal::Concat("input '", input.key, "'");
      if (!node.FindInput(input.key)) {
        where.Fail(line, internal::Concat(what, " is unknown; the inputs of ", node.kind(), " '", entry.id, "' are ",
                                          FormatNameList(node.InputNames())));
      }
      std::size_t source = 0;
      connections.emplace_back(input.key, Select(input.value, line, where, what, &source));
      entry.feeds.push_back(source);
    }
    try {
      builder_.Connect(target, connections);
    } catch (const std::exception& e) {
      where.Fail(entry.line, e.what());
    }
  }

  retarget::OutputCombiner ReadOutputs(const Entry& outputs) {
    const int line = LineOf(outputs.value, LineOf(outputs.key_node, 1));
    if (!outputs.value.IsMap() || outputs.value.size() == 0) {
      where_.Fail(line, internal::Concat("key 'outputs': expected a non-empty mapping of output name to "
                                         "[node id, output name], got ",
                                         outputs.value.IsMap() ? "an empty mapping" : Describe(outputs.value)));
    }
    std::vector<std::pair<std::string, retarget::OutputSelector>> selected;
    for (const Entry& output : MapEntries(outputs.value, where_, "output")) {
      std::size_t source = 0;
      const int output_line = LineOf(output.key_node, line);
      selected.emplace_back(output.key,
                            Select(output.value, output_line, where_, internal::Concat("output '", output.key, "'"),
                                   &source));
      output_nodes_.push_back(source);
    }
    try {
      return retarget::OutputCombiner(std::move(selected));
    } catch (const std::exception& e) {
      where_.Fail(line, e.what());
    }
  }

  // Checked here rather than left to GraphBuilder::Build so that the message points at the node's line.
  void CheckEveryNodeFeedsAnOutput() const {
    std::vector<char> used(nodes_.size(), 0);
    std::vector<std::size_t> stack = output_nodes_;
    while (!stack.empty()) {
      const std::size_t index = stack.back();
      stack.pop_back();
      if (used[index]) continue;
      used[index] = 1;
      for (std::size_t source : nodes_[index].feeds) stack.push_back(source);
    }
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (!used[i]) {
        Where{where_.source, nodes_[i].id}.Fail(
            nodes_[i].line, "does not feed any graph output; connect it to one (through `inputs` or `outputs`) or "
                            "remove it");
      }
    }
  }

  const NodeRegistry& registry_;
  Where where_;
  retarget::GraphBuilder builder_;
  std::vector<std::unique_ptr<FixedMap>> node_maps_;
  std::vector<NodeEntry> nodes_;
  std::vector<std::size_t> output_nodes_;
};

}  // namespace

retarget::Graph ParsePipeline(std::string_view text, std::string_view source_name, const NodeRegistry& registry) {
  return Loader(source_name, registry).Load(text);
}

retarget::Graph LoadPipelineFile(const std::filesystem::path& path, const NodeRegistry& registry) {
  const std::string name = path.string();
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(name.c_str(), "rb"), &std::fclose);
  if (file == nullptr) TB_THROW("LoadPipelineFile(): cannot open '", name, "': ", std::strerror(errno));
  std::string text;
  char chunk[4096];
  std::size_t count = 0;
  while ((count = std::fread(chunk, 1, sizeof(chunk), file.get())) > 0) text.append(chunk, count);
  if (std::ferror(file.get())) TB_THROW("LoadPipelineFile(): cannot read '", name, "': ", std::strerror(errno));
  return ParsePipeline(text, name, registry);
}

}  // namespace tb::pipeline
