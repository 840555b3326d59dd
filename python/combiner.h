#pragma once

// The compiled side of an OutputCombiner: one engine graph, and the plan for moving Python values in and out of it
// frame by frame (one frame per call, or a batch of frames in one call).

#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "python/values.h"
#include "retarget/graph/graph.h"

namespace tb::python {

/// upstream's ComputeContext: the graph time, the reset pulse and the execution state of one frame.
struct FrameContext {
  retarget::GraphTime graph_time;
  bool reset = false;
  retarget::ExecutionState execution_state = retarget::ExecutionState::kUnknown;
};

/// The steady clock in nanoseconds: the graph time of a frame computed without a context, as upstream's default.
std::int64_t MonotonicNs();

/// A compiled graph and how Python reaches it. Its leaf inputs are looked up with Python keys made once, its
/// outputs leave through OutputReaders made once, so a frame builds no names and parses no strings.
class CompiledGraph {
 public:
  explicit CompiledGraph(retarget::Graph graph);

  /// One frame: upstream's execute_pipeline({leaf name: {input name: group}}, context). Every leaf input not given
  /// is absent. `copy` false returns read-only views of the output buffers, valid until the next compute.
  /// @throws tb::Error naming the leaf, input, slot and what was expected for a value that does not fit
  pybind11::dict Compute(pybind11::handle leaf_inputs, const std::optional<FrameContext>& context, bool copy);

  /// N frames in one call. `leaf_inputs` is shaped like Compute's with every value holding all N frames, frame
  /// first: an array slot an array [N, *shape] of its dtype, a float/int/bool slot an array [N], a joint-state slot a
  /// dict {"joint_names": [str] (J), "positions": float[N, J], "velocities"?, "efforts"?: float[N, J],
  /// "valid"?: bool[N, J], "device_id"?: str, "sample_time_ns"?: int[N]}. Frame i has graph time `times_ns[i]`
  /// (sim and real), reset `reset[i]` (default false) and `execution_state`. `present`, shaped like `leaf_inputs`
  /// with bool[N] masks, makes an input absent in the frames where its mask is false (its rows there are ignored). Returns {output: TensorGroup} whose
  /// slots hold every frame ([N, *shape] arrays, [N] for scalars; rows of frames where the group was absent are
  /// zero) and whose `frames_present` is bool[N]. The frames run without the GIL.
  /// @throws tb::Error for inputs that do not fit, before any frame runs
  pybind11::dict ComputeBatch(pybind11::handle leaf_inputs, pybind11::handle times_ns, pybind11::handle reset,
                              pybind11::handle present, retarget::ExecutionState execution_state);

  retarget::Graph& graph() { return *graph_; }
  /// Keeps the graph alive for as long as Python holds it (views, parameter states).
  const std::shared_ptr<retarget::Graph>& shared_graph() const { return graph_; }

 private:
  struct LeafInputPlan {
    pybind11::str key;
    std::size_t index;  // of the graph's leaf input
    std::string where;  // "leaf '<node>' input '<input>'", for messages
    std::vector<pybind11::str> slot_keys;
  };
  struct LeafNodePlan {
    pybind11::str key;
    std::string name;
    std::vector<LeafInputPlan> inputs;
  };

  // Calls `write(plan, value)` for every leaf input `leaf_inputs` gives, and refuses a leaf or input the graph
  // does not have.
  template <typename Write>
  void ForEachGivenInput(pybind11::handle leaf_inputs, Write&& write);
  void SetInputsAbsent();

  std::shared_ptr<retarget::Graph> graph_;
  std::vector<LeafNodePlan> leaves_;
  std::vector<OutputReader> outputs_;
};

}  // namespace tb::python
