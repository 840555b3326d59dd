#pragma once

// The rules every command applies to its command line, in one place:
//   - a usage error (a flag out of its range, an unknown choice, flags that contradict each other) throws
//     UsageError, which teleopbench's main turns into exit code 2, like CLI11's own parse errors (every other error
//     exits 1);
//   - every numeric flag is bounded with InRange, whose message names the flag, and NaN or infinity never pass;
//   - an output never resolves to one of the command's inputs (CheckOutputIsNotAnInput), so a typo cannot overwrite
//     the recording or pipeline a command reads.

#include <CLI/CLI.hpp>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/core/error.h"

namespace tb::cli {

/// A command line that cannot mean anything: exit code 2.
class UsageError : public Error {
 public:
  using Error::Error;
};

/// A run that completed and wrote its outputs but failed a pass criterion of its scenario: exit code 3.
class CriteriaFailed : public Error {
 public:
  using Error::Error;
};

/// Runs `parse` (a library's parser of a flag's value, which throws tb::Error) and rethrows its error as a
/// UsageError that starts with `flag_context` ("run: --action"), so a bad value exits 2 and names its flag.
template <typename Parse>
auto ParseFlagValue(std::string_view flag_context, Parse&& parse) -> decltype(parse()) {
  try {  // the CLI is a catch site: the library's message gains the flag's name
    return parse();
  } catch (const std::exception& error) {
    throw UsageError(std::string(flag_context) + ": " + error.what());
  }
}

/// Parses "JOINT=VALUE" items (a repeatable flag such as run's --device-offset or render's --joint) into pairs in
/// the given order. A missing '=', an empty joint or a value that is not one finite number is a UsageError that
/// starts with `flag_context` and shows `example` ("elbow_flex=0.1").
std::vector<std::pair<std::string, double>> ParseJointValues(const std::vector<std::string>& items,
                                                             std::string_view flag_context, std::string_view example);

/// Exit codes of teleopbench.
inline constexpr int kExitError = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitCriteriaFailed = 3;

/// A CLI11 check for a numeric flag: finite and within [min, max] (or (min, max] when `min_open`). CLI11 prefixes
/// its message with the flag's name.
CLI::Validator InRange(double min, double max, bool min_open = false);

/// One input of a command, for CheckOutputIsNotAnInput: the flag that names it and its path ("-" and "" are
/// skipped: stdin, or not given).
struct NamedPath {
  std::string_view flag;
  std::string path;
};

/// Throws UsageError if `output` (a file, or a folder that will be replaced as a whole when `output_is_folder`) is
/// the same file as one of `inputs` (through any spelling or link), or, for a folder, holds one of them.
void CheckOutputIsNotAnInput(std::string_view caller, const NamedPath& output, const std::vector<NamedPath>& inputs,
                             bool output_is_folder = false);

}  // namespace tb::cli

/// Throws tb::cli::UsageError built from the remaining arguments unless `condition` holds.
#define TB_USAGE_UNLESS(condition, ...)                                                  \
  do {                                                                                   \
    if (!(condition)) throw ::tb::cli::UsageError(::tb::internal::Concat(__VA_ARGS__));  \
  } while (false)
