#include "sim/cli/usage.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <system_error>

namespace tb::cli {
namespace {

namespace fs = std::filesystem;

// The path with every existing part resolved (links, "..", "."); a part that does not exist yet is kept as spelt.
fs::path Resolved(const std::string& path) {
  std::error_code error;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path, error), error);
  return error ? fs::absolute(path) : resolved;
}

bool SameFile(const std::string& a, const std::string& b) {
  std::error_code error;
  if (fs::exists(a, error) && fs::exists(b, error)) {
    const bool same = fs::equivalent(a, b, error);  // the same inode, whatever the names
    if (!error) return same;
  }
  return Resolved(a) == Resolved(b);
}

bool IsInside(const std::string& path, const std::string& folder) {
  const fs::path inner = Resolved(path);
  const fs::path outer = Resolved(folder);
  auto o = outer.begin();
  auto i = inner.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

std::string FormatLimit(double value) {
  if (value == std::floor(value) && std::abs(value) < 1e18) return std::to_string(static_cast<long long>(value));
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

CLI::Validator InRange(double min, double max, bool min_open) {
  const std::string range = (min_open ? "(" : "[") + FormatLimit(min) + ", " + FormatLimit(max) + "]";
  return CLI::Validator(
      [=](const std::string& text) -> std::string {
        double value = 0.0;
        std::size_t used = 0;
        try {  // this is the CLI: std::stod's exceptions become the flag's message
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) return "'" + text + "' is not a number";
        const bool above_min = min_open ? value > min : value >= min;
        if (!std::isfinite(value) || !above_min || value > max) {
          return "must be in " + range + ", got " + text;
        }
        return {};
      },
      "in " + range);
}

void CheckOutputIsNotAnInput(std::string_view caller, const NamedPath& output, const std::vector<NamedPath>& inputs,
                             bool output_is_folder) {
  if (output.path.empty() || output.path == "-") return;
  for (const NamedPath& input : inputs) {
    if (input.path.empty() || input.path == "-") continue;
    TB_USAGE_UNLESS(!SameFile(output.path, input.path), caller, ": ", output.flag, " '", output.path,
                    "' is the same file as ", input.flag, " '", input.path, "'; writing it would destroy the input");
    TB_USAGE_UNLESS(!output_is_folder || !IsInside(input.path, output.path), caller, ": ", output.flag, " '",
                    output.path, "' holds ", input.flag, " '", input.path,
                    "'; the outputs replace that folder as a whole, which would destroy the input");
  }
}

std::vector<std::pair<std::string, double>> ParseJointValues(const std::vector<std::string>& items,
                                                             std::string_view flag_context, std::string_view example) {
  std::vector<std::pair<std::string, double>> values;
  values.reserve(items.size());
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    TB_USAGE_UNLESS(eq != std::string::npos && eq > 0, flag_context, " '", item, "': expected JOINT=VALUE, e.g. ",
                    example);
    const std::string_view number = std::string_view(item).substr(eq + 1);
    // from_chars takes no leading '+'; a user writing elbow_flex=+0.1 means 0.1.
    const bool plus = number.size() > 1 && number[0] == '+' && number[1] != '-';
    const std::string_view digits = plus ? number.substr(1) : number;
    double value = 0.0;
    const std::from_chars_result parsed = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    TB_USAGE_UNLESS(!digits.empty() && parsed.ec == std::errc() && parsed.ptr == digits.data() + digits.size() &&
                        std::isfinite(value),
                    flag_context, " '", item, "': '", number, "' is not a finite number");
    values.emplace_back(item.substr(0, eq), value);
  }
  return values;
}

}  // namespace tb::cli
