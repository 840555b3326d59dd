#pragma once

// ConfigReader: how a node factory reads its `config:` mapping of a pipeline file (see node_registry.h for the
// factories, pipeline_file.h for the format). Implemented in config_reader.cc.

#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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

  /// A rows x cols matrix of finite numbers, row-major: `rows` lists of `cols` numbers, or one flat list of
  /// rows * cols numbers. The message says "expected a 4x4 matrix ...".
  std::optional<std::vector<double>> GetOptionalDoubleMatrix(std::string_view key, std::size_t rows, std::size_t cols);

  /// true or false (also True/TRUE/False/FALSE).
  bool GetBool(std::string_view key);
  std::optional<bool> GetOptionalBool(std::string_view key);

  /// A mapping of string to string, in file order (for joint_map). Repeated keys are an error.
  std::vector<std::pair<std::string, std::string>> GetStringMap(std::string_view key);
  std::optional<std::vector<std::pair<std::string, std::string>>> GetOptionalStringMap(std::string_view key);

  /// A mapping of string to finite number, in file order (for scale, offset, sign). Repeated keys are an error.
  std::vector<std::pair<std::string, double>> GetDoubleMap(std::string_view key);
  std::optional<std::vector<std::pair<std::string, double>>> GetOptionalDoubleMap(std::string_view key);

  /// A mapping, read with its own ConfigReader (keys named `<key>.<sub key>` in messages). The loader checks its
  /// unknown keys, as for the top-level mapping.
  ConfigReader GetObject(std::string_view key);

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

}  // namespace tb::pipeline
