#pragma once

// Live-tunable parameters of a node, after Isaac Teleop's ParameterState (NVIDIA/IsaacTeleop@eb2cbd57:
// src/python/isaacteleop/retargeting_engine/interface/parameter_state.py and tunable_parameter.py).
//
// Threading model: any thread may Set/Get/Reset at any time (and load or save it: retarget/pipeline/parameter_file.h). Those calls change the *requested* values
// only. The thread that computes the graph calls Sync() at the start of every frame (Graph::Compute does this for
// every node before any node computes), which applies the requested values and calls each changed parameter's
// sync function. So a change takes effect at the next frame boundary, never in the middle of a frame, and all
// nodes of one frame see one consistent set of values.
//
// Deviations from upstream, on purpose:
//   - a batch Set is all-or-nothing: every value is validated before any is applied;
//   - loading a parameter file (pipeline::LoadParameterFile) validates every value (upstream skips validation) and
//     is also all-or-nothing;
//   - a float parameter rejects a bool, and an int parameter rejects a bool or a fractional number;
//   - a sync function runs when its parameter changes (and once at registration), not on every frame.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace tb::retarget {

enum class ParameterKind : std::uint8_t { kBool, kInt, kFloat, kVector };

/// A parameter value: bool, int64, double, or a fixed-length vector of doubles.
using ParameterValue = std::variant<bool, std::int64_t, double, std::vector<double>>;

/// The description of one parameter: name, kind, default, inclusive bounds and a human description.
struct ParameterSpec {
  std::string name;
  std::string description;
  ParameterKind kind = ParameterKind::kFloat;
  ParameterValue default_value = 0.0;
  // Bounds, inclusive. kInt uses min_int/max_int; kFloat uses min_float/max_float; kVector uses per-element
  // min_elements/max_elements (empty means unbounded).
  std::int64_t min_int = std::numeric_limits<std::int32_t>::min();
  std::int64_t max_int = std::numeric_limits<std::int32_t>::max();
  double min_float = -std::numeric_limits<double>::infinity();
  double max_float = std::numeric_limits<double>::infinity();
  std::vector<std::string> element_names;  ///< kVector only: one name per element
  std::vector<double> min_elements;
  std::vector<double> max_elements;
  bool saveable = true;  ///< included in a saved parameter file (pipeline::SaveParameterFile)

  /// @throws std::exception if the default is out of bounds or min >= max.
  static ParameterSpec Bool(std::string name, std::string description, bool default_value);
  static ParameterSpec Int(std::string name, std::string description, std::int64_t default_value,
                           std::int64_t min_value = std::numeric_limits<std::int32_t>::min(),
                           std::int64_t max_value = std::numeric_limits<std::int32_t>::max());
  static ParameterSpec Float(std::string name, std::string description, double default_value,
                             double min_value = -std::numeric_limits<double>::infinity(),
                             double max_value = std::numeric_limits<double>::infinity());
  /// Scalar bounds broadcast to every element. @throws std::exception if the default's length differs from
  /// the number of element names, or if element_names is empty.
  static ParameterSpec Vector(std::string name, std::string description, std::vector<std::string> element_names,
                              std::vector<double> default_value,
                              double min_value = -std::numeric_limits<double>::infinity(),
                              double max_value = std::numeric_limits<double>::infinity());

  /// Why `value` is not valid for this parameter (wrong kind, wrong length, out of bounds, NaN or infinite);
  /// std::nullopt if it is valid. Besides its own kind, a float parameter accepts an int64 and an int parameter
  /// accepts a double with an integral value; ParameterState stores them converted to the parameter's kind. A bool
  /// is only ever a bool.
  std::optional<std::string> Validate(const ParameterValue& value) const;
  /// What this parameter accepts, for "expected ..., got ..." messages ("a number", "3 numbers [x, y, z]").
  std::string Expectation() const;
};

/// The parameters of one node.
class ParameterState {
 public:
  /// Called on the compute thread with the applied value.
  using SyncFn = std::function<void(const ParameterValue&)>;

  /// `name` is the owner's name, used in messages (usually the node name).
  explicit ParameterState(std::string name);

  ParameterState(const ParameterState&) = delete;
  ParameterState& operator=(const ParameterState&) = delete;

  /// Registers a parameter and calls `sync` with its default at once, so the owner's members are initialised
  /// before Add returns. Start-up only (not thread-safe against Set). `sync` may be empty (no callback).
  /// @throws std::exception on a duplicate name or an inconsistent spec (bounds, default, element names).
  void Add(ParameterSpec spec, SyncFn sync);

  const std::string& name() const { return name_; }
  const std::vector<ParameterSpec>& specs() const { return specs_; }
  /// @throws std::exception listing the known parameters if there is none named `name`.
  const ParameterSpec& spec(std::string_view name) const;

  // ---- any thread ----

  /// Requests a new value (converted to the parameter's kind, see ParameterSpec::Validate).
  /// @throws std::exception naming the parameter if it is unknown or the value is invalid.
  void Set(std::string_view name, const ParameterValue& value);
  /// Requests several values at once: all are validated first, and nothing changes if any is invalid.
  void Set(const std::vector<std::pair<std::string, ParameterValue>>& values);
  /// The latest requested value. @throws std::exception if there is no such parameter.
  ParameterValue Get(std::string_view name) const;
  std::vector<std::pair<std::string, ParameterValue>> GetAll() const;
  /// Requests every parameter's default.
  void ResetToDefaults();

  // ---- compute thread ----

  /// Applies requested changes and calls the sync function of each changed parameter (outside the lock, so a sync
  /// function may call Get). Cheap when nothing changed (one atomic load); does not allocate.
  void Sync();

 private:
  std::optional<std::size_t> Find(std::string_view name) const;
  // Like Find, but throws a message starting with `function` that lists the parameters.
  std::size_t IndexOf(std::string_view function, std::string_view name) const;
  void RequestLocked(std::size_t index, const ParameterValue& value);

  std::string name_;
  std::vector<ParameterSpec> specs_;
  std::vector<SyncFn> sync_fns_;

  mutable std::mutex mutex_;          // guards requested_ and changed_
  std::vector<ParameterValue> requested_;
  std::vector<char> changed_;         // per parameter: requested_ differs from what the compute thread has seen
  std::atomic<bool> any_changed_{false};
  std::vector<ParameterValue> applied_;  // compute thread only
  std::vector<char> to_notify_;          // compute thread only: Sync's scratch, sized at Add so Sync never allocates
};

}  // namespace tb::retarget
