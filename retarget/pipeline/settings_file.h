#pragma once

// A flat YAML settings file -- a teleopbench scenario is one: a mapping of keys to a scalar, a list of scalars, or a
// nested block that the caller parses itself (an inline pipeline). Each setting keeps its line, so the caller's
// messages name the file, the line and the key. yaml-cpp stays private to tb::pipeline.
//
//   scene: so101_follower
//   duration: 10
//   device-offset: [elbow_flex=0.1, wrist_flex=-0.05]
//   pipeline:            # a block: kept as YAML text
//     nodes: [...]

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tb::pipeline {

struct Setting {
  std::string key;
  std::vector<std::string> values;  ///< a scalar: one value; a list: its items (each a scalar)
  bool is_list = false;
  std::string block;  ///< a mapping: its YAML text (values empty)
  int line = 0;       ///< of the key, from 1
};

struct SettingsFile {
  std::string source;  ///< the file as named in messages
  std::vector<Setting> settings;  ///< in file order; no key twice
};

/// Reads `path` (a regular file of at most kMaxConfigFileBytes). @throws std::exception naming the file and line for
/// a YAML syntax error, a document that is not a mapping, a key given twice, a null value, or a list item that is not
/// a scalar.
SettingsFile ReadSettingsFile(const std::filesystem::path& path);

/// The same for text held in memory; `source` names it in messages.
SettingsFile ParseSettings(std::string_view text, std::string_view source);

}  // namespace tb::pipeline
