#pragma once

// The JSON-lines frame format of `teleopbench retarget`: one frame of graph inputs per input line, one line of graph
// outputs per frame. Other tools drive the CLI with it, so it is a stable contract.
//
// Input line (one JSON object; a blank line is an error):
//   {"t_ns": 1000, "reset": false, "state": "running",
//    "inputs": {"<leaf node id>": {"<input name>": VALUE or null}}}
//   t_ns    required integer; the frame's GraphTime (both sim_time_ns and real_time_ns); it increases line by line
//   reset   optional bool, default false (a one-frame pulse)
//   state   optional "running" | "paused" | "stopped" | "unknown", default "running"
//   inputs  optional, default {}. Keys are leaf node ids, then their input names. null, or leaving an input out,
//           means absent; a required leaf input (a ValueInput with optional: false) must be given every frame.
// VALUE is an object {"<slot name>": value} with every slot of the input's group and no other:
//   float slot        a number
//   int slot          an integral number
//   bool slot         true or false (or 0 or 1)
//   array slot        nested lists following the shape ((4,4) -> [[..4..], x4]) or one flat list of all elements,
//                     row-major; integer dtypes need integral numbers in their range
//   joint-state slot  {"device_id": str, "joints": [{"name": str, "position": num, "velocity"?: num,
//                     "effort"?: num, "valid"?: bool (default true)}], "sample_time_ns"?: int (default t_ns)};
//                     the frame's arrival_time_ns is t_ns
// except that for a group whose only slot is a joint-state frame (JointStateSource's "deviceio_joint_state") VALUE
// is the frame object itself. Wherever a float is expected, the strings "NaN", "Infinity" and "-Infinity" stand for
// the non-finite values. Every error names `<source>:<line>:`, the leaf, input, slot and what was expected.
//
// Output line, one per frame, in graph output order and slot order:
//   {"t_ns": 1000, "outputs": {"action": {"action_flat": [0.1, 0.2]}, "<absent output>": null}}
// Arrays are nested by shape (a 1-D action is a flat list). Numbers are in shortest round-trip form: float32
// elements as float (0.1f prints 0.1), float slots and float64 as double, integers as integers; non-finite values
// as the strings above. Joint-state slots are written as the input object above, with "valid" always present.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/compute_context.h"
#include "retarget/graph/graph.h"

namespace tb::pipeline {

/// JSON has no NaN or infinity: these strings stand for them in both directions (reader: frames_reader.cc, writer:
/// frames_writer.cc).
inline constexpr std::string_view kNaN = "NaN";
inline constexpr std::string_view kInfinity = "Infinity";
inline constexpr std::string_view kNegativeInfinity = "-Infinity";

/// The longest input line read (a frame of kMaxJointsPerFrame joints takes about 100 KB).
inline constexpr std::size_t kMaxFrameLineBytes = std::size_t{16} << 20;  // 16 MiB

/// Fills a graph's leaf inputs from input lines.
class FrameReader {
 public:
  /// Keeps a reference to `graph`, which must outlive the reader. `source_name` stands for the frames in messages
  /// (a file name, or "<stdin>").
  FrameReader(retarget::Graph& graph, std::string source_name);
  ~FrameReader();
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;

  /// Parses one input line (without its line break; a trailing '\r' is whitespace) and writes the graph's leaf
  /// inputs: every leaf input is made absent first, then the given ones are filled. `line_number` is 1-based.
  /// @returns the frame's context, for Graph::Compute.
  /// @throws std::exception `<source>:<line_number>: ...` if the line does not follow the format above, naming
  /// the leaf, input and slot at fault. The leaf inputs are then unspecified (but safe to overwrite).
  retarget::ComputeContext ReadLine(std::string_view line, std::size_t line_number);

 private:
  struct Input {
    std::string name;
    retarget::LeafInputId id;
    const retarget::PortSpec* spec;
  };
  struct Leaf {
    std::string node;
    std::vector<Input> inputs;
  };

  retarget::Graph* graph_;
  std::string source_;
  std::vector<Leaf> leaves_;
  std::vector<std::string> leaf_names_;      // for messages
  std::vector<std::string> non_leaf_names_;  // to explain why a connected node cannot be fed
  class RepeatedKeyFinder;
  std::unique_ptr<RepeatedKeyFinder> repeated_keys_;  // its key sets reused from line to line
  std::optional<std::int64_t> last_t_ns_;  // of the last line read whole: times must increase
};

/// Formats a graph's outputs as output lines.
class FrameWriter {
 public:
  /// Keeps a reference to `graph`, which must outlive the writer.
  explicit FrameWriter(const retarget::Graph& graph);

  /// Appends the output line of the graph's current outputs, with its '\n', to `out` (which is not cleared, so a
  /// caller can reuse one string and keep its capacity).
  void AppendLine(std::int64_t t_ns, std::string& out) const;

 private:
  const retarget::Graph* graph_;
  std::vector<std::string> output_keys_;             // `"action":`, escaped once here
  std::vector<std::vector<std::string>> slot_keys_;  // per output, `"action_flat":`
};

}  // namespace tb::pipeline
