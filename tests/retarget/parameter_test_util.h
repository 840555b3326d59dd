#pragma once

// Shared by the ParameterState tests and the parameter-file tests: the four parameters of upstream's save/load
// tests, bound to an owner's members.

#include <cstdint>
#include <vector>

#include "retarget/graph/parameter_state.h"

namespace tb::retarget::testing {

// The owner's members, written only by sync functions, i.e. only on the thread that calls Sync (and in Add).
struct Tunables {
  bool enabled = false;
  double alpha = -1.0;
  std::int64_t count = -1;
  std::vector<double> position;
  int enabled_syncs = 0;
  int alpha_syncs = 0;
  int count_syncs = 0;
  int position_syncs = 0;
};

// The four parameters the upstream save/load tests use, bound to `tunables`.
void AddStandardParameters(ParameterState& state, Tunables& tunables) {
  state.Add(ParameterSpec::Bool("enabled", "Enable the thing", false), [&tunables](const ParameterValue& value) {
    tunables.enabled = std::get<bool>(value);
    ++tunables.enabled_syncs;
  });
  state.Add(ParameterSpec::Float("alpha", "Blend factor", 0.5, 0.0, 1.0), [&tunables](const ParameterValue& value) {
    tunables.alpha = std::get<double>(value);
    ++tunables.alpha_syncs;
  });
  state.Add(ParameterSpec::Int("count", "How many", 10, 0, 100), [&tunables](const ParameterValue& value) {
    tunables.count = std::get<std::int64_t>(value);
    ++tunables.count_syncs;
  });
  state.Add(ParameterSpec::Vector("position", "Offset", {"x", "y", "z"}, {1.0, 2.0, 3.0}, -10.0, 10.0),
            [&tunables](const ParameterValue& value) {
              tunables.position = std::get<std::vector<double>>(value);
              ++tunables.position_syncs;
            });
}

}  // namespace tb::retarget::testing
