#pragma once

// The node registry: the extension point of pipeline files. Every `kind:` in a pipeline file names a factory here.
//
// The built-in kinds are the joint-space ones (JointStateSource, JointStateRetargeter, TensorReorderer, ValueInput,
// EePoseRateLimiter, JointRateLimiter, JointLeadCompensator; node_registry.cc) and Isaac Teleop's XR sources,
// transforms and retargeters (builtin_kinds.h). A program adds its own kinds before it loads a pipeline:
//
//   tb::pipeline::NodeRegistry::Global().Register(
//       "Doubler", [](const std::string& id, tb::pipeline::ConfigReader& config) {
//         config.ExpectKeys({"joints", "gain"});
//         std::vector<std::string> joints = config.GetStringList("joints");
//         double gain = config.GetOptionalDouble("gain").value_or(2.0);
//         return std::make_unique<Doubler>(id, std::move(joints), gain);
//       });
//
// A factory reads its configuration only through the ConfigReader, whose getters produce located messages
// ("pipe.yaml:9: node 'x': config key 'gain': expected a number, got a list"). After the factory returns, the
// loader rejects any config key that the factory neither declared with ExpectKeys nor read, so a typo in a
// file is never ignored. A factory may throw for an invalid combination of values: the loader prefixes the
// message with the file, line and node.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/node.h"
#include "retarget/pipeline/config_reader.h"

namespace tb::pipeline {

/// Makes the node `id` from its configuration. Throw (tb::Error or any std::exception) for an invalid one.
using NodeFactory = std::function<std::unique_ptr<retarget::Node>(const std::string& id, ConfigReader& config)>;

/// A map from node kind to factory.
///
/// Not thread-safe: register every kind at start-up, before pipelines are loaded on other threads.
class NodeRegistry {
 public:
  /// An empty registry (no built-in kinds); see Global() and RegisterBuiltInKinds().
  NodeRegistry() = default;

  /// The registry that LoadPipelineFile uses by default, created on first use with the built-in kinds.
  static NodeRegistry& Global();

  /// Adds a kind. @throws std::exception if `kind` is empty, already registered, or `factory` is empty.
  void Register(std::string kind, NodeFactory factory);

  /// The factory of `kind`, or nullptr. Nullable.
  const NodeFactory* Find(std::string_view kind) const;
  /// The registered kinds, sorted, for messages.
  std::vector<std::string> Kinds() const;

 private:
  std::map<std::string, NodeFactory, std::less<>> factories_;
};

/// Registers every built-in kind (see the format comment in pipeline_file.h, and xr_pose_kinds.cc and
/// xr_command_kinds.cc for the XR kinds' config keys).
void RegisterBuiltInKinds(NodeRegistry& registry);

}  // namespace tb::pipeline
