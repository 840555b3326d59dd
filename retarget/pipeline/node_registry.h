#pragma once

// The node registry: the extension point of pipeline files. Every `kind:` in a pipeline file names a factory here.
//
// The six built-in kinds are JointStateSource, JointStateRetargeter, TensorReorderer, ValueInput, EePoseRateLimiter
// and JointRateLimiter. A program adds its own kinds before it loads a pipeline:
//
//   tb::pipeline::NodeRegistry::Global().Register(
//       "Doubler", [](const std::string& id, tb::pipeline::ConfigReader& config) {
//         config.ExpectKeys({"joints", "gain"});
//         std::vector<std::string> joints = config.GetStringList("joints");
//         double gain = config.GetOptionalDouble("gain").value_or(2.0);
//         return std::make_unique<Doubler>(id, std::move(joints), gain);
//       });
//
// A factory reads its configuration only through the ConfigReader, whose getters produce located messages
// ("pipe.yaml:9: node 'x': config key 'gain': expected a number, got a list"). After the factory returns, the
// loader rejects any config key that the factory neither declared with ExpectKeys nor read, so a typo in a
// file is never ignored. A factory may throw for an invalid combination of values: the loader prefixes the
// message with the file, line and node.

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/graph/node.h"

namespace tb::pipeline {

/// Typed, located access to one `config:` mapping of a pipeline file (or one object nested in it).
///
/// Every getter marks its key as known. A required getter throws tb::Error if the key is missing; every getter
/// throws tb::Error if the value has the wrong type. Messages have the form
/// `<file>:<line>: node '<id>': config key '<key>': <what was expected>`.
/// The YAML library stays behind the pointer to the implementation.
class ConfigReader {
 public:
  struct Impl;

  /// Made by the pipeline loader; a factory only receives one.
  explicit ConfigReader(std::unique_ptr<Impl> impl);
  ~ConfigReader();
  ConfigReader(ConfigReader&&) noexcept;
  ConfigReader& operator=(ConfigReader&&) noexcept;
  ConfigReader(const ConfigReader&) = delete;
  ConfigReader& operator=(const ConfigReader&) = delete;

  /// Declares every key this configuration accepts and rejects at once any other key, listing `keys`. Call it
  /// first, so that a misspelt key is reported as unknown rather than the correct spelling as missing.
  /// @throws std::exception if a key of the mapping is not in `keys`.
  void ExpectKeys(std::initializer_list<std::string_view> keys);

  /// Whether `key` is given with a value. A null value (`key: ~`, `key:` or JSON null) counts as not given for
  /// Has() and the optional getters; the required getters reject it. Marks the key as known.
  bool Has(std::string_view key);

  std::string GetString(std::string_view key);
  std::optional<std::string> GetOptionalString(std::string_view key);
  /// A file path. A relative path is taken relative to the directory of the pipeline file, so a pipeline and the
  /// files it names (a URDF) can move together.
  std::optional<std::string> GetOptionalPath(std::string_view key);
  /// A string that must be one of `choices`; the message lists them.
  std::string GetChoice(std::string_view key, std::initializer_list<std::string_view> choices);
  std::optional<std::string> GetOptionalChoice(std::string_view key, std::initializer_list<std::string_view> choices);

  std::vector<std::string> GetStringList(std::string_view key);
  std::optional<std::vector<std::string>> GetOptionalStringList(std::string_view key);

  /// A finite number. Quoted scalars ("1.5") are strings, not numbers.
  double GetDouble(std::string_view key);
  std::optional<double> GetOptionalDouble(std::string_view key);

  /// true or false (also True/TRUE/False/FALSE).
  bool GetBool(std::string_view key);
  std::optional<bool> GetOptionalBool(std::string_view key);

  /// A mapping of string to string, in file order (for joint_map). Repeated keys are an error.
  std::vector<std::pair<std::string, std::string>> GetStringMap(std::string_view key);
  std::optional<std::vector<std::pair<std::string, std::string>>> GetOptionalStringMap(std::string_view key);

  /// A mapping of string to finite number, in file order (for scale, offset, sign). Repeated keys are an error.
  std::vector<std::pair<std::string, double>> GetDoubleMap(std::string_view key);
  std::optional<std::vector<std::pair<std::string, double>>> GetOptionalDoubleMap(std::string_view key);

  /// A list of mappings, each read with its own ConfigReader (keys named `<key>[i].<sub key>` in messages).
  /// The loader checks the unknown keys of each element, as for the top-level mapping.
  std::vector<ConfigReader> GetObjectList(std::string_view key);

  /// Throws tb::Error `<file>:<line of key>: node '<id>': config key '<key>': <message>`; the line is that of the
  /// whole mapping if the key is not given. For value combinations that no single getter can check.
  [[noreturn]] void Fail(std::string_view key, std::string_view message) const;
  /// Throws tb::Error `<file>:<line of the mapping>: node '<id>': <message>`.
  [[noreturn]] void Fail(std::string_view message) const;

  /// `<file>:<line>: node '<id>': ` for the mapping; prefixes messages about this configuration.
  std::string Location() const;

  /// Throws for the first key that was neither declared (ExpectKeys) nor read, listing the known keys; recurses
  /// into the readers made by GetObjectList. The loader calls this after the factory returns.
  void CheckAllKeysUsed() const;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Makes the node `id` from its configuration. Throw (tb::Error or any std::exception) for an invalid one.
using NodeFactory = std::function<std::unique_ptr<retarget::Node>(const std::string& id, ConfigReader& config)>;

/// A map from node kind to factory.
///
/// Not thread-safe: register every kind at start-up, before pipelines are loaded on other threads.
class NodeRegistry {
 public:
  /// An empty registry (no built-in kinds); see Global() and RegisterBuiltInKinds().
  NodeRegistry() = default;

  /// The registry that LoadPipelineFile uses by default, created on first use with the built-in kinds.
  static NodeRegistry& Global();

  /// Adds a kind. @throws std::exception if `kind` is empty, already registered, or `factory` is empty.
  void Register(std::string kind, NodeFactory factory);

  /// The factory of `kind`, or nullptr. Nullable.
  const NodeFactory* Find(std::string_view kind) const;
  /// The registered kinds, sorted, for messages.
  std::vector<std::string> Kinds() const;

 private:
  std::map<std::string, NodeFactory, std::less<>> factories_;
};

/// Registers JointStateSource, JointStateRetargeter, TensorReorderer and ValueInput (see node_registry.cc for their
/// config keys, or the format comment in pipeline_file.h).
void RegisterBuiltInKinds(NodeRegistry& registry);

}  // namespace tb::pipeline
