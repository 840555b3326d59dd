#include "retarget/graph/compute_context.h"

#include <array>
#include <utility>

namespace tb::retarget {
namespace {
constexpr std::array<std::pair<ExecutionState, std::string_view>, 4> kStateNames{{
    {ExecutionState::kUnknown, "unknown"},
    {ExecutionState::kStopped, "stopped"},
    {ExecutionState::kPaused, "paused"},
    {ExecutionState::kRunning, "running"},
}};
}  // namespace

std::string_view ExecutionStateName(ExecutionState state) {
  for (const auto& [value, name] : kStateNames) {
    if (value == state) return name;
  }
  return "unknown";
}

std::optional<ExecutionState> ParseExecutionState(std::string_view name) {
  for (const auto& [value, known] : kStateNames) {
    if (known == name) return value;
  }
  return std::nullopt;
}

}  // namespace tb::retarget
