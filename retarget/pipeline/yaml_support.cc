#include "retarget/pipeline/yaml_support.h"

#include <algorithm>
#include <cstddef>

namespace tb::pipeline::yaml_support {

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

std::vector<Entry> MapEntries(const YAML::Node& map, const Where& where, std::string_view what,
                              std::string_view prefix) {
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

}  // namespace tb::pipeline::yaml_support
