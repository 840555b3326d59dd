#include "retarget/pipeline/config_reader.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "retarget/core/error.h"
#include "retarget/pipeline/yaml_support.h"

namespace tb::pipeline {

using yaml_support::Describe;
using yaml_support::Entry;
using yaml_support::FindEntry;
using yaml_support::LineOf;
using yaml_support::MapEntries;
using yaml_support::Where;

namespace {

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

// Here rather than in the loader, so that only this file knows ConfigReader::Impl.
namespace yaml_support {

ConfigReader MakeConfigReader(const YAML::Node& config, int line, const Where& where) {
  auto impl = std::make_unique<ConfigReader::Impl>();
  impl->where = where;
  impl->state = MakeConfigState(config, line, "", where);
  return ConfigReader(std::move(impl));
}

}  // namespace yaml_support

ConfigReader::ConfigReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigReader::~ConfigReader() = default;
ConfigReader::ConfigReader(ConfigReader&&) noexcept = default;
ConfigReader& ConfigReader::operator=(ConfigReader&&) noexcept = default;

void ConfigReader::ExpectKeys(std::initializer_list<std::string_view> keys) {
  for (std::string_view key : keys) impl_->Know(key);
  for (const Entry& entry : impl_->state->entries) {
    if (std::find(keys.begin(), keys.end(), entry.key) == keys.end()) {
      const std::string expected =
          keys.size() == 0 ? std::string("this kind takes no config") : "expected one of " + FormatNameList(keys);
      impl_->where.Fail(LineOf(entry.key_node, impl_->state->line),
                        internal::Concat("config key '", impl_->Name(entry.key), "' is unknown; ", expected));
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

std::optional<std::vector<double>> ConfigReader::GetOptionalDoubleMatrix(std::string_view key, std::size_t rows,
                                                                         std::size_t cols) {
  const Entry* entry = impl_->Find(key);
  if (entry == nullptr) return std::nullopt;
  const std::string expected = internal::Concat("a ", rows, "x", cols, " matrix (", rows, " lists of ", cols,
                                                " numbers, or ", rows * cols, " numbers)");
  const YAML::Node& value = entry->value;
  if (!value.IsSequence()) impl_->FailValue(*entry, value, expected);
  std::vector<double> out;
  out.reserve(rows * cols);
  auto add = [&](const YAML::Node& item, std::size_t row, std::size_t col) {
    std::optional<double> number = ParseNumber(item);
    if (!number) {
      impl_->FailValue(*entry, item, "a finite number", internal::Concat(" element [", row, "][", col, "]"));
    }
    out.push_back(*number);
  };
  if (value.size() == rows * cols && value.size() > 0 && value[0].IsScalar()) {
    for (std::size_t i = 0; i < value.size(); ++i) add(value[i], i / cols, i % cols);
    return out;
  }
  if (value.size() != rows) impl_->FailValue(*entry, value, expected);
  for (std::size_t r = 0; r < rows; ++r) {
    const YAML::Node row = value[r];
    if (!row.IsSequence() || row.size() != cols) impl_->FailValue(*entry, value, expected);
    for (std::size_t c = 0; c < cols; ++c) add(row[c], r, c);
  }
  return out;
}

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

ConfigReader ConfigReader::GetObject(std::string_view key) {
  const Entry& entry = impl_->Require(key, "a mapping");
  if (!entry.value.IsMap()) impl_->FailValue(entry, entry.value, "a mapping");
  auto impl = std::make_unique<Impl>();
  impl->where = impl_->where;
  impl->state = MakeConfigState(entry.value, LineOf(entry.value, LineOf(entry.key_node, impl_->state->line)),
                                internal::Concat(impl_->Name(key), "."), impl_->where);
  impl_->state->children.push_back(impl->state);
  return ConfigReader(std::move(impl));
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

}  // namespace tb::pipeline
