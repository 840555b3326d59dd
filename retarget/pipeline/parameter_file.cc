#include "retarget/pipeline/parameter_file.h"

#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "retarget/core/atomic_file.h"
#include "retarget/core/read_file.h"
#include "retarget/core/error.h"

namespace tb::pipeline {
namespace {

using retarget::ParameterSpec;
using retarget::ParameterValue;
// Ordered, so that a saved file lists the parameters in registration order and a load reports the first bad entry
// in file order.
using Json = nlohmann::ordered_json;

Json ToJson(const ParameterValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b;
  if (const std::int64_t* i = std::get_if<std::int64_t>(&value)) return *i;
  if (const double* d = std::get_if<double>(&value)) return *d;
  return std::get<std::vector<double>>(value);
}

// The ParameterValue a JSON item spells, or nullopt if it is none (a string, null, an object, a mixed array).
// Whether it suits the parameter is left to Validate.
std::optional<ParameterValue> FromJson(const Json& item) {
  if (item.is_boolean()) return ParameterValue(item.get<bool>());
  // The parser stores a non-negative integer as unsigned; only one beyond int64 becomes a double.
  constexpr auto kInt64Max = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (item.is_number_unsigned() && item.get<std::uint64_t>() > kInt64Max) return ParameterValue(item.get<double>());
  if (item.is_number_integer()) return ParameterValue(item.get<std::int64_t>());
  if (item.is_number()) return ParameterValue(item.get<double>());
  if (!item.is_array()) return std::nullopt;
  std::vector<double> values;
  values.reserve(item.size());
  for (const Json& element : item) {
    if (!element.is_number()) return std::nullopt;
    values.push_back(element.get<double>());
  }
  return ParameterValue(std::move(values));
}

std::vector<std::string> ParameterNames(const retarget::ParameterState& state) {
  std::vector<std::string> names;
  for (const ParameterSpec& spec : state.specs()) names.push_back(spec.name);
  return names;
}

}  // namespace

void SaveParameterFile(const retarget::ParameterState& state, const std::filesystem::path& path) {
  const std::string where = internal::Concat("SaveParameterFile(): ", path.string());
  Json document = Json::object();
  // One consistent snapshot of the requested values (another thread may be setting them).
  const std::vector<std::pair<std::string, ParameterValue>> values = state.GetAll();
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (state.specs()[i].saveable) document[values[i].first] = ToJson(values[i].second);
  }
  WriteFileAtomically(path, document.dump(2) + "\n", where);
}

void LoadParameterFile(retarget::ParameterState& state, const std::filesystem::path& path) {
  const std::string where = internal::Concat("LoadParameterFile(): ", path.string());
  const std::string text = ReadRegularFile(path, kMaxConfigFileBytes, "LoadParameterFile()", "parameter file");
  Json document;
  try {
    document = Json::parse(text);
  } catch (const Json::exception& e) {
    // Translated, not swallowed: callers see one exception type, and the parser's message keeps the position.
    TB_THROW(where, ": not valid JSON: ", e.what());
  }
  TB_THROW_UNLESS(document.is_object(), where, ": expected a JSON object {name: value}, got ", document.type_name());

  // Check every entry before requesting any, so that a bad file changes nothing; Set then takes them as one batch.
  std::vector<std::pair<std::string, ParameterValue>> checked;
  checked.reserve(document.size());
  for (const auto& item : document.items()) {
    const std::string& key = item.key();
    const ParameterSpec* parameter = nullptr;
    for (const ParameterSpec& spec : state.specs()) {
      if (spec.name == key) parameter = &spec;
    }
    TB_THROW_UNLESS(parameter != nullptr, where, ": unknown parameter '", key, "' for node '", state.name(),
                    "'; the parameters are ", FormatNameList(ParameterNames(state)));
    const std::optional<ParameterValue> value = FromJson(item.value());
    TB_THROW_UNLESS(value.has_value(), where, ": parameter '", key, "': expected ", parameter->Expectation(),
                    ", got ", item.value().dump());
    if (std::optional<std::string> why = parameter->Validate(*value)) {
      TB_THROW(where, ": parameter '", key, "': ", *why);
    }
    checked.emplace_back(key, *value);
  }
  state.Set(checked);
}

}  // namespace tb::pipeline
