#include "retarget/pipeline/settings_file.h"

#include <yaml-cpp/yaml.h>

#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "retarget/pipeline/yaml_support.h"

namespace tb::pipeline {

using yaml_support::Describe;
using yaml_support::LineOf;

SettingsFile ReadSettingsFile(const std::filesystem::path& path) {
  const std::string text = ReadRegularFile(path, kMaxConfigFileBytes, "ReadSettingsFile()", "settings");
  return ParseSettings(text, path.string());
}

SettingsFile ParseSettings(std::string_view text, std::string_view source) {
  const yaml_support::Where where{std::string(source), {}};
  const YAML::Node document = yaml_support::LoadOneDocument(text, where);
  SettingsFile file{std::string(source), {}};
  if (!document.IsDefined() || document.IsNull()) return file;
  if (!document.IsMap()) where.Fail(LineOf(document, 1), "expected a mapping of keys to values, got " + Describe(document));
  for (const yaml_support::Entry& entry : yaml_support::MapEntries(document, where, "key")) {
    Setting setting{.key = entry.key, .line = LineOf(entry.key_node, 1)};
    const YAML::Node& value = entry.value;
    if (value.IsNull()) {
      where.Fail(setting.line, internal::Concat("key '", entry.key, "' has no value"));
    } else if (value.IsScalar()) {
      setting.values.push_back(value.Scalar());
    } else if (value.IsSequence()) {
      setting.is_list = true;
      for (std::size_t i = 0; i < value.size(); ++i) {
        if (!value[i].IsScalar()) {
          where.Fail(LineOf(value[i], setting.line), internal::Concat("key '", entry.key, "' item ", i,
                                                                      ": expected a value, got ", Describe(value[i])));
        }
        setting.values.push_back(value[i].Scalar());
      }
    } else {
      YAML::Emitter block;
      block << value;
      setting.block = block.c_str();
    }
    file.settings.push_back(std::move(setting));
  }
  return file;
}

}  // namespace tb::pipeline
