// The teleopbench Python module: Isaac Teleop's retargeting graph API (names and call shapes of
// NVIDIA/IsaacTeleop@eb2cbd57 src/python/isaacteleop/retargeting_engine/interface/ and .../retargeters/, as its
// docs use them in docs/source/references/retargeting/) over the C++ engine.
//
// A Python node is a description -- kind, name, configuration -- checked at once by making the engine node through
// the pipeline files' kind registry (pipeline::MakeNodeFromJson), so each kind's configuration is read in one place.
// connect() checks the wiring at once, the same way, on a scratch GraphBuilder. An OutputCombiner compiles its
// graph when it is made and computes it frame by frame when called; the graph owns fresh nodes, so two combiners
// built from the same Python nodes never share state.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "python/combiner.h"
#include "python/run.h"
#include "python/values.h"
#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/pipeline/node_config.h"
#include "retarget/pipeline/node_registry.h"
#include "retarget/pipeline/parameter_file.h"
#include "retarget/pipeline/pipeline_file.h"

namespace tb::python {
namespace {

namespace py = pybind11;
using nlohmann::json;
using retarget::ComputeContext;
using retarget::ExecutionState;
using retarget::Graph;
using retarget::GraphBuilder;
using retarget::NodeHandle;

// ---- descriptions: nodes, subgraphs, selectors ----

struct PyNode;
struct PySubgraph;

// upstream's OutputSelector: one output of a node used as a leaf (subgraph == nullptr) or of a connected node.
struct Selector {
  std::shared_ptr<PyNode> node;
  std::shared_ptr<PySubgraph> subgraph;
  std::string output;
};

struct PyNode {
  std::string kind;
  std::string name;
  std::string config_json;
  std::unique_ptr<retarget::Node> prototype;  // the ports, and proof that the configuration is valid
};

// upstream's RetargeterSubgraph: a node with its inputs wired.
struct PySubgraph {
  std::shared_ptr<PyNode> target;
  std::vector<std::pair<std::string, Selector>> connections;
};

// What messages call a kind's configuration.
std::string SourceName(const std::string& kind) { return "teleopbench." + kind; }

// The engine nodes that compute some outputs, with their graph ids. A leaf (a node used through its own output())
// and each subgraph is one engine node; a leaf keeps its name, which its inputs are fed by; a connected node whose
// name another one of the graph uses is called `<name> (<kind>)` (upstream's SO-101 example names its source and
// its retargeter both "leader").
class Assembly {
 public:
  void Visit(const Selector& selector) {
    const void* key = selector.subgraph ? static_cast<const void*>(selector.subgraph.get())
                                        : static_cast<const void*>(selector.node.get());
    if (index_.count(key) != 0) return;
    if (selector.subgraph) {
      for (const auto& connection : selector.subgraph->connections) Visit(connection.second);
    }
    index_[key] = vertices_.size();
    vertices_.push_back(Vertex{selector.node, selector.subgraph.get(), {}});
  }

  // Makes every node through the registry, adds it to `builder` and connects it (the engine's checks).
  std::vector<NodeHandle> AddTo(GraphBuilder& builder) {
    AssignIds();
    std::vector<NodeHandle> handles;
    handles.reserve(vertices_.size());
    for (const Vertex& vertex : vertices_) {
      handles.push_back(builder.Add(pipeline::MakeNodeFromJson(vertex.node->kind, vertex.id, vertex.node->config_json,
                                                                SourceName(vertex.node->kind))));
      if (vertex.subgraph == nullptr) continue;
      retarget::Connections connections;
      for (const auto& [input, source] : vertex.subgraph->connections) {
        connections.emplace_back(input, handles[IndexOf(source)].Output(source.output));
      }
      handles.back().Connect(connections);
    }
    return handles;
  }

  std::size_t IndexOf(const Selector& selector) const {
    const void* key = selector.subgraph ? static_cast<const void*>(selector.subgraph.get())
                                        : static_cast<const void*>(selector.node.get());
    return index_.at(key);
  }

 private:
  struct Vertex {
    std::shared_ptr<PyNode> node;
    const PySubgraph* subgraph;
    std::string id;
  };

  void AssignIds() {
    std::map<std::string, int> uses;
    std::map<std::string, const Vertex*> leaves;
    for (const Vertex& vertex : vertices_) {
      ++uses[vertex.node->name];
      if (vertex.subgraph != nullptr) continue;
      auto [it, added] = leaves.emplace(vertex.node->name, &vertex);
      TB_THROW_UNLESS(added, "two leaf nodes are named '", vertex.node->name, "' (", it->second->node->kind, " and ",
                      vertex.node->kind, "); leaf inputs are fed by node name, so give them different names");
    }
    std::map<std::string, int> taken;
    for (Vertex& vertex : vertices_) {
      const std::string& name = vertex.node->name;
      vertex.id = vertex.subgraph == nullptr || uses[name] == 1 ? name : name + " (" + vertex.node->kind + ")";
      if (int count = taken[vertex.id]++; count > 0) vertex.id += " #" + std::to_string(count + 1);
    }
  }

  std::vector<Vertex> vertices_;
  std::map<const void*, std::size_t> index_;
};

Selector OutputOf(const std::shared_ptr<PyNode>& node, std::shared_ptr<PySubgraph> subgraph, const std::string& name) {
  node->prototype->OutputIndex(name);  // throws naming the node and listing its outputs
  return Selector{node, std::move(subgraph), name};
}

// ---- configuration: Python values -> the JSON a pipeline file's `config:` would hold ----

json ToJson(py::handle value, const std::string& key) {
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<std::int64_t>();
  if (py::isinstance<py::float_>(value)) {
    const double number = value.cast<double>();
    TB_THROW_UNLESS(std::isfinite(number), "config key '", key, "': expected a finite number, got ", number);
    return number;
  }
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  const py::module_ numpy = py::module_::import("numpy");
  if (py::isinstance(value, numpy.attr("ndarray")) || py::isinstance(value, numpy.attr("generic"))) {
    return ToJson(value.attr("tolist")(), key);
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    json out = json::array();
    for (py::handle item : py::reinterpret_borrow<py::sequence>(value)) out.push_back(ToJson(item, key));
    return out;
  }
  if (py::isinstance<py::dict>(value)) {
    json out = json::object();
    for (auto item : py::reinterpret_borrow<py::dict>(value)) {
      TB_THROW_UNLESS(py::isinstance<py::str>(item.first), "config key '", key, "': keys must be str, got ",
                      std::string(py::str(py::type::handle_of(item.first).attr("__name__"))));
      const std::string sub = py::str(item.first);
      out[sub] = ToJson(item.second, key + "." + sub);
    }
    return out;
  }
  if (py::hasattr(value, "__dict__")) return ToJson(value.attr("__dict__"), key);  // a config object (dataclass)
  TB_THROW("config key '", key, "': cannot pass a ", std::string(py::str(py::type::handle_of(value).attr("__name__"))));
}

// A ValueInput's tensor_group_type (upstream: TransformMatrix(), OptionalType(HandInput()), ...).
struct GroupTypeRef {
  std::string standard;             // a standard group's name, or empty
  std::vector<std::string> joints;  // else a named scalar group "joints"
  bool optional = false;
};

// How a kind is called from Python: upstream's positional parameters, in order (a keyword may name any of them and
// any config key), and class constants.
struct KindSignature {
  std::vector<std::string> positional;
  std::vector<std::pair<std::string, std::string>> constants;
};

const std::map<std::string, KindSignature>& Signatures() {
  static const auto* signatures = new std::map<std::string, KindSignature>{
      {"JointStateSource",
       {{"name", "collection_id", "joint_names"}, {{"JOINTS", "joints"}, {"DEVICEIO_JOINT_STATE", "deviceio_joint_state"}}}},
      {"JointStateRetargeter",
       {{"name", "mode", "config"},
        {{"JOINTS", "joints"}, {"ROBOT_EE_POS", "robot_ee_pos"}, {"JOINT_TARGETS", "joint_targets"},
         {"EE_POSE", "ee_pose"}, {"GRIPPER_COMMAND", "gripper_command"}}}},
      {"TensorReorderer", {{"input_config", "output_order", "name", "input_types"}, {{"OUTPUT", "output"}}}},
      {"ValueInput", {{"name", "tensor_group_type"}, {{"VALUE", "value"}}}},
      {"EePoseRateLimiter", {{"name", "config"}, {{"EE_POSE", "ee_pose"}}}},
      {"JointRateLimiter", {{"name", "joint_names", "config"}, {{"JOINT_TARGETS", "joint_targets"}}}},
      {"JointLeadCompensator", {{"name", "joint_names", "config"}, {{"JOINT_TARGETS", "joint_targets"}}}},
      {"HeadSource", {{"name"}, {{"HEAD", "head"}}}},
      {"HandsSource", {{"name"}, {{"LEFT", "hand_left"}, {"RIGHT", "hand_right"}}}},
      {"ControllersSource", {{"name"}, {{"LEFT", "controller_left"}, {"RIGHT", "controller_right"}}}},
      {"FullBodySource", {{"name"}, {{"FULL_BODY", "full_body"}}}},
      {"Generic3AxisPedalSource", {{"name", "collection_id"}, {{"PEDALS", "pedals"}}}},
      {"HandTransform", {{"name"}, {}}},
      {"ControllerTransform", {{"name"}, {}}},
      {"HeadTransform", {{"name"}, {}}},
      {"DexBiManualRetargeter", {{"left_config", "right_config", "target_joint_names", "name"}, {}}},
      {"SO101GripperRetargeter", {{"name", "input_device"}, {}}},
      {"SO101ClutchRetargeter", {{"name", "home_base_T_ee"}, {}}},
  };
  return *signatures;
}

// The rest (Se3AbsRetargeter, GripperRetargeter, the TriHand, locomotion and foot-pedal retargeters,
// DexHandRetargeter): upstream's `Retargeter(config, name)`.
const KindSignature& SignatureOf(const std::string& kind) {
  static const KindSignature config_then_name{{"config", "name"}, {}};
  auto it = Signatures().find(kind);
  return it == Signatures().end() ? config_then_name : it->second;
}

// Binds a call's arguments to parameter names (positional first, then keywords).
py::dict BindArguments(const std::string& kind, const py::tuple& args, const py::dict& kwargs) {
  const KindSignature& signature = SignatureOf(kind);
  if (args.size() > signature.positional.size()) {
    throw py::type_error(kind + "() takes at most " + std::to_string(signature.positional.size()) +
                         " positional arguments (" + std::to_string(args.size()) + " given)");
  }
  py::dict bound;
  for (std::size_t i = 0; i < args.size(); ++i) bound[py::str(signature.positional[i])] = args[i];
  for (auto item : kwargs) {
    if (bound.contains(item.first)) {
      throw py::type_error(kind + "() got multiple values for argument '" + std::string(py::str(item.first)) + "'");
    }
    bound[item.first] = item.second;
  }
  return bound;
}

// upstream's TensorReorderer(input_config={input: [element, ...]}, output_order, input_types={input: "array"}) as
// the kind's config: inputs [{name, type, elements}] in input_config order.
json ReordererInputs(const std::string& name, py::handle input_config, py::handle input_types) {
  if (!py::isinstance<py::dict>(input_config)) {
    TB_THROW(SourceName("TensorReorderer"), ": node '", name, "': input_config: expected a dict of input name to a "
             "list of element names");
  }
  py::dict types = input_types.is_none() ? py::dict() : py::reinterpret_borrow<py::dict>(input_types);
  json inputs = json::array();
  for (auto item : py::reinterpret_borrow<py::dict>(input_config)) {
    json entry = {{"name", ToJson(item.first, "input_config")},
                  {"elements", ToJson(item.second, "input_config." + std::string(py::str(item.first)))}};
    if (types.contains(item.first)) entry["type"] = ToJson(types[item.first], "input_types");
    inputs.push_back(std::move(entry));
  }
  for (auto item : types) {
    TB_THROW_UNLESS(py::reinterpret_borrow<py::dict>(input_config).contains(item.first), SourceName("TensorReorderer"),
                    ": node '", name, "': input_types names '", std::string(py::str(item.first)),
                    "', which is not an input of input_config");
  }
  return inputs;
}

// The arguments of a kind's constructor as its registry config; `name` is taken out.
json ConfigOf(const std::string& kind, py::dict bound, std::string& name) {
  if (!bound.contains("name")) throw py::type_error(kind + "() missing required argument 'name'");
  if (!py::isinstance<py::str>(bound["name"])) throw py::type_error(kind + "(): name must be a str");
  name = py::str(bound["name"]);
  json config = json::object();
  auto take = [&](const char* key) {
    py::object value = bound.contains(key) ? py::reinterpret_borrow<py::object>(bound[key]) : py::object(py::none());
    if (bound.contains(key)) PyDict_DelItemString(bound.ptr(), key);
    return value;
  };
  take("name");
  if (kind == "TensorReorderer") {
    const py::object input_config = take("input_config");
    const py::object input_types = take("input_types");
    if (!input_config.is_none()) config["inputs"] = ReordererInputs(name, input_config, input_types);
  } else if (kind == "ValueInput") {
    const py::object type = take("tensor_group_type");
    if (!type.is_none()) {
      if (!py::isinstance<GroupTypeRef>(type)) {
        throw py::type_error("ValueInput(): tensor_group_type must be a group type such as TransformMatrix() or "
                             "OptionalType(HandInput())");
      }
      const auto& ref = type.cast<const GroupTypeRef&>();
      if (ref.standard.empty()) config["joints"] = ref.joints;
      else config["type"] = ref.standard;
      config["optional"] = ref.optional;
    }
  }
  const py::object settings = take("config");
  if (!settings.is_none()) {
    const json fields = ToJson(settings, "config");
    TB_THROW_UNLESS(fields.is_object(), SourceName(kind), ": node '", name, "': config: expected a config object or "
                    "a dict");
    for (const auto& [key, value] : fields.items()) config[key] = value;
  }
  for (auto item : bound) {
    const std::string key = py::str(item.first);
    TB_THROW_UNLESS(!config.contains(key), SourceName(kind), ": node '", name, "': '", key,
                    "' is given both as an argument and in config");
    config[key] = ToJson(item.second, key);
  }
  return config;
}

std::shared_ptr<PyNode> MakeNode(const std::string& kind, const py::tuple& args, const py::dict& kwargs) {
  auto node = std::make_shared<PyNode>();
  node->kind = kind;
  const json config = ConfigOf(kind, BindArguments(kind, args, kwargs), node->name);
  node->config_json = config.dump();
  node->prototype = pipeline::MakeNodeFromJson(kind, node->name, node->config_json, SourceName(kind));
  return node;
}

// ---- connect ----

std::vector<std::pair<std::string, Selector>> ReadSelectors(const py::dict& mapping, const char* what) {
  std::vector<std::pair<std::string, Selector>> out;
  for (auto item : mapping) {
    if (!py::isinstance<py::str>(item.first)) throw py::type_error(std::string(what) + ": keys must be str");
    if (!py::isinstance<Selector>(item.second)) {
      throw py::type_error(std::string(what) + " '" + std::string(py::str(item.first)) +
                           "': expected an OutputSelector (node.output(name)), got " +
                           std::string(py::str(py::type::handle_of(item.second).attr("__name__"))));
    }
    out.emplace_back(py::str(item.first), item.second.cast<Selector>());
  }
  return out;
}

std::shared_ptr<PySubgraph> Connect(const std::shared_ptr<PyNode>& node, const py::dict& mapping) {
  auto subgraph = std::make_shared<PySubgraph>();
  subgraph->target = node;
  subgraph->connections = ReadSelectors(mapping, "connect()");
  // The engine checks the wiring now (unknown and missing inputs, types, joint-name lists), as upstream's connect.
  Assembly assembly;
  assembly.Visit(Selector{node, subgraph, {}});
  GraphBuilder scratch;
  assembly.AddTo(scratch);
  return subgraph;
}

// The transform node upstream's `source.transformed(world_T_anchor)` adds: every output of the source moved by a
// 4x4 transform, under the same output names.
std::shared_ptr<PySubgraph> Transformed(const std::shared_ptr<PyNode>& source, const Selector& transform) {
  static const std::map<std::string, std::string> kTransformOf = {
      {"HandsSource", "HandTransform"}, {"ControllersSource", "ControllerTransform"}, {"HeadSource", "HeadTransform"}};
  auto it = kTransformOf.find(source->kind);
  TB_THROW_UNLESS(it != kTransformOf.end(), source->kind, " '", source->name,
                  "': transformed() is for HandsSource, ControllersSource and HeadSource");
  auto node = MakeNode(it->second, py::make_tuple(source->name + "_transformed"), py::dict());
  py::dict mapping;
  for (const std::string& output : source->prototype->OutputNames()) mapping[py::str(output)] = OutputOf(source, nullptr, output);
  mapping["transform"] = transform;
  return Connect(node, mapping);
}

// ---- the compiled graph ----

ExecutionState ReadState(py::handle value) {
  if (py::isinstance<ExecutionState>(value)) return value.cast<ExecutionState>();
  if (py::isinstance<py::str>(value)) {
    const std::string text = py::str(value);
    if (std::optional<ExecutionState> state = retarget::ParseExecutionState(text)) return *state;
    TB_THROW("execution_state: expected one of [unknown, stopped, paused, running], got '", text, "'");
  }
  throw py::type_error("execution_state: expected an ExecutionState or its name");
}

py::object ParameterToPython(const retarget::ParameterValue& value) {
  return std::visit([](const auto& v) -> py::object { return py::cast(v); }, value);
}

retarget::ParameterValue ParameterFromPython(py::handle value, const std::string& name) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<std::int64_t>();
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  const py::module_ numpy = py::module_::import("numpy");
  if (py::isinstance(value, numpy.attr("generic"))) return ParameterFromPython(value.attr("item")(), name);
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) || py::isinstance<py::array>(value)) {
    return numpy.attr("asarray")(value, py::arg("dtype") = "float64").attr("tolist")().cast<std::vector<double>>();
  }
  TB_THROW("parameter '", name, "': expected a bool, int, float or list of floats, got ",
           std::string(py::str(py::type::handle_of(value).attr("__name__"))));
}


// upstream's ParameterState of one node of a compiled graph; keeps the graph alive while Python holds it.
struct NodeParameters {
  std::shared_ptr<Graph> graph;
  retarget::ParameterState* state;

  void Set(const py::dict& values) {
    std::vector<std::pair<std::string, retarget::ParameterValue>> batch;
    for (auto item : values) {
      const std::string name = py::str(item.first);
      batch.emplace_back(name, ParameterFromPython(item.second, name));
    }
    state->Set(batch);
  }

  py::dict Get(const std::vector<std::string>& names) const {
    py::dict out;
    for (const std::string& name : names) out[py::str(name)] = ParameterToPython(state->Get(name));
    return out;
  }

  py::dict GetAll() const {
    py::dict out;
    for (const auto& [name, value] : state->GetAll()) out[py::str(name)] = ParameterToPython(value);
    return out;
  }

  py::dict Specs() const {
    static const char* const kKindNames[] = {"bool", "int", "float", "vector"};
    py::dict out;
    for (const retarget::ParameterSpec& spec : state->specs()) {
      py::dict entry;
      entry["kind"] = kKindNames[static_cast<int>(spec.kind)];
      entry["description"] = spec.description;
      entry["default"] = ParameterToPython(spec.default_value);
      entry["saveable"] = spec.saveable;
      switch (spec.kind) {
        case retarget::ParameterKind::kBool: break;
        case retarget::ParameterKind::kInt:
          entry["min"] = spec.min_int;
          entry["max"] = spec.max_int;
          break;
        case retarget::ParameterKind::kFloat:
          entry["min"] = spec.min_float;
          entry["max"] = spec.max_float;
          break;
        case retarget::ParameterKind::kVector:
          entry["element_names"] = spec.element_names;
          entry["min"] = spec.min_elements;
          entry["max"] = spec.max_elements;
          break;
      }
      out[py::str(spec.name)] = entry;
    }
    return out;
  }
};

// upstream's OutputCombiner: the named outputs it was built from (for connect()) and their compiled graph.
class PyCombiner {
 public:
  explicit PyCombiner(const py::dict& mapping)
      : outputs_(ReadSelectors(mapping, "OutputCombiner")), compiled_(Build(outputs_)) {}

  // A pipeline file's graph (load_pipeline): it computes like a built one, but its outputs cannot feed a connect().
  explicit PyCombiner(Graph graph) : compiled_(std::move(graph)) {}

  Selector Output(const std::string& name) const {
    TB_THROW_UNLESS(!outputs_.empty(), "OutputCombiner: the outputs of a loaded pipeline file cannot be connected; "
                    "build the pipeline in Python to connect its outputs");
    std::vector<std::string> names;
    for (const auto& output : outputs_) {
      if (output.first == name) return output.second;
      names.push_back(output.first);
    }
    TB_THROW("OutputCombiner: output '", name, "' not found; the outputs are ", FormatNameList(names));
  }

  py::dict Compute(py::handle leaf_inputs, const std::optional<FrameContext>& context, bool copy) {
    return compiled_.Compute(leaf_inputs, context, copy);
  }

  NodeParameters Parameters(const std::string& node) {
    retarget::ParameterState* state = graph().FindNode(node).parameter_state();
    TB_THROW_UNLESS(state != nullptr, "node '", node, "' has no tunable parameters");
    return NodeParameters{compiled_.shared_graph(), state};
  }

  CompiledGraph& compiled() { return compiled_; }
  Graph& graph() { return compiled_.graph(); }

 private:
  static Graph Build(const std::vector<std::pair<std::string, Selector>>& outputs) {
    TB_THROW_UNLESS(!outputs.empty(), "OutputCombiner: must provide at least one output to combine");
    Assembly assembly;
    for (const auto& output : outputs) assembly.Visit(output.second);
    GraphBuilder builder;
    const std::vector<NodeHandle> handles = assembly.AddTo(builder);
    std::vector<std::pair<std::string, retarget::OutputSelector>> selected;
    for (const auto& [name, selector] : outputs) {
      selected.emplace_back(name, handles[assembly.IndexOf(selector)].Output(selector.output));
    }
    return std::move(builder).Build(retarget::OutputCombiner(std::move(selected)));
  }

  std::vector<std::pair<std::string, Selector>> outputs_;
  CompiledGraph compiled_;
};

// pybind11's record of ComputeContext, looked up once: a py::cast looks a type up by hashing its name, twice per
// call with the isinstance check, which cost a sixth of a step.
const py::detail::type_info* context_type = nullptr;

const FrameContext& ContextOf(py::handle context) {
  if (!PyObject_TypeCheck(context.ptr(), context_type->type)) {
    throw py::type_error("OutputCombiner(): context must be a ComputeContext, got " + TypeName(context));
  }
  auto* instance = reinterpret_cast<py::detail::instance*>(context.ptr());
  return *static_cast<const FrameContext*>(instance->get_value_and_holder(context_type).value_ptr());
}

// OutputCombiner.__call__(leaf_inputs=None, context=None, *, copy=True). The arguments are read here: pybind11's
// matching of named arguments costs about as much as the rest of a frame.
py::dict CallCombiner(PyCombiner& combiner, const py::args& args, const py::kwargs& kwargs) {
  if (args.size() > 2) {
    throw py::type_error("OutputCombiner(): takes at most 2 positional arguments (leaf_inputs, context), " +
                         std::to_string(args.size()) + " given");
  }
  py::handle leaf_inputs = args.size() > 0 ? args[0] : py::handle(Py_None);
  py::handle context = args.size() > 1 ? args[1] : py::handle(Py_None);
  bool copy = true;
  for (auto item : kwargs) {
    const std::string name = py::str(item.first);
    if (name == "leaf_inputs" && args.size() < 1) {
      leaf_inputs = item.second;
    } else if (name == "context" && args.size() < 2) {
      context = item.second;
    } else if (name == "copy") {
      if (!PyBool_Check(item.second.ptr())) throw py::type_error("OutputCombiner(): copy must be a bool");
      copy = item.second.ptr() == Py_True;
    } else {
      throw py::type_error("OutputCombiner(): unexpected or repeated argument '" + name +
                           "'; the arguments are (leaf_inputs=None, context=None, *, copy=True)");
    }
  }
  std::optional<FrameContext> frame;
  if (!context.is_none()) frame = ContextOf(context);
  return combiner.Compute(leaf_inputs, frame, copy);
}

GroupTypeRef Standard(std::string name) { return GroupTypeRef{std::move(name), {}, false}; }

}  // namespace
}  // namespace tb::python

PYBIND11_MODULE(teleopbench, m) {
  using namespace tb::python;  // NOLINT: the module's body is this file's
  using tb::FormatNameList;
  namespace retarget = tb::retarget;
  namespace pipeline = tb::pipeline;
  m.doc() = "Isaac Teleop's retargeting graph API on teleopbench's C++ engine (preview; see README.md)";
  const auto& error = pybind11::register_exception<tb::Error>(m, "Error", PyExc_ValueError);
  AddTensorGroupType(m, error);

  py::class_<Selector>(m, "OutputSelector", "One output of a node (node.output(name))")
      .def_property_readonly("output_name", [](const Selector& s) { return s.output; })
      .def_property_readonly("node_name", [](const Selector& s) { return s.node->name; });

  py::class_<GroupTypeRef>(m, "TensorGroupType", "A group type for ValueInput (TransformMatrix(), HandInput(), ...)")
      .def_property_readonly("is_optional", [](const GroupTypeRef& g) { return g.optional; })
      .def("__repr__", [](const GroupTypeRef& g) {
        const std::string inner = g.standard.empty() ? "joints " + FormatNameList(g.joints) : g.standard + "()";
        return g.optional ? "OptionalType(" + inner + ")" : inner;
      });
  for (const char* name :
       {"HandInput", "HeadInput", "ControllerInput", "FullBodyInput", "TransformMatrix", "Generic3AxisPedalInput"}) {
    m.def(name, [name]() { return Standard(name); }, (std::string("The standard group type ") + name).c_str());
  }
  m.def("JointsType", [](std::vector<std::string> joints) { return GroupTypeRef{{}, std::move(joints), false}; },
        py::arg("joint_names"), "A group of one float per joint name (a ValueInput of joint targets)");
  m.def("OptionalType", [](GroupTypeRef type) {
    type.optional = true;
    return type;
  }, "The same group type, optional: a ValueInput that may be left unfed (absent)");

  py::enum_<ExecutionState>(m, "ExecutionState")
      .value("UNKNOWN", ExecutionState::kUnknown)
      .value("STOPPED", ExecutionState::kStopped)
      .value("PAUSED", ExecutionState::kPaused)
      .value("RUNNING", ExecutionState::kRunning);
  py::class_<retarget::GraphTime>(m, "GraphTime")
      .def(py::init([](std::optional<std::int64_t> sim, std::optional<std::int64_t> real) {
             const std::int64_t now = MonotonicNs();
             return retarget::GraphTime{sim.value_or(now), real.value_or(sim.value_or(now))};
           }),
           py::arg("sim_time_ns") = py::none(), py::arg("real_time_ns") = py::none())
      .def_readwrite("sim_time_ns", &retarget::GraphTime::sim_time_ns)
      .def_readwrite("real_time_ns", &retarget::GraphTime::real_time_ns);
  py::class_<FrameContext>(m, "ComputeContext", "The context of one frame: graph time, reset pulse, execution state")
      .def(py::init([](std::optional<retarget::GraphTime> time, bool reset, py::object state) {
             FrameContext context;
             const std::int64_t now = MonotonicNs();
             context.graph_time = time.value_or(retarget::GraphTime{now, now});
             context.reset = reset;
             context.execution_state = ReadState(state);
             return context;
           }),
           py::arg("graph_time") = py::none(), py::arg("reset") = false,
           py::arg("execution_state") = ExecutionState::kUnknown)
      .def_readwrite("graph_time", &FrameContext::graph_time)
      .def_readwrite("reset", &FrameContext::reset)
      .def_readwrite("execution_state", &FrameContext::execution_state);
  context_type = py::detail::get_type_info(typeid(FrameContext));

  py::class_<PySubgraph, std::shared_ptr<PySubgraph>>(m, "RetargeterSubgraph", "A node with its inputs connected")
      .def("output", [](const std::shared_ptr<PySubgraph>& s, const std::string& name) {
        return OutputOf(s->target, s, name);
      });

  py::class_<PyNode, std::shared_ptr<PyNode>> base(m, "BaseRetargeter", "A graph node of one registered kind");
  base.def(py::init(&MakeNode), py::arg("kind"), py::arg("args"), py::arg("kwargs"))
      .def_property_readonly("name", [](const PyNode& n) { return n.name; })
      .def_property_readonly("kind", [](const PyNode& n) { return n.kind; })
      .def("input_names", [](const PyNode& n) { return n.prototype->InputNames(); })
      .def("output_names", [](const PyNode& n) { return n.prototype->OutputNames(); })
      .def("output", [](const std::shared_ptr<PyNode>& n, const std::string& name) { return OutputOf(n, nullptr, name); })
      .def("connect", &Connect, py::arg("inputs"))
      .def("transformed", &Transformed, py::arg("world_T_anchor"));

  // One class per registered kind, under the kind's name: Kind(*args, **kwargs) binds upstream's parameters.
  const py::object type = py::module_::import("builtins").attr("type");
  for (const std::string& kind : tb::pipeline::NodeRegistry::Global().Kinds()) {
    py::dict attributes;
    attributes["__module__"] = "teleopbench";
    for (const auto& [constant, value] : SignatureOf(kind).constants) attributes[py::str(constant)] = value;
    // The positional parameters, for the type stub's generator (scripts/gen_python_stub.py) and for help().
    attributes["_PARAMETERS"] = py::tuple(py::cast(SignatureOf(kind).positional));
    py::object cls = type(kind, py::make_tuple(base), attributes);
    cls.attr("__init__") = py::cpp_function(
        [kind, base_init = base.attr("__init__")](py::object self, py::args args, py::kwargs kwargs) {
          base_init(self, kind, py::tuple(args), py::dict(kwargs));
        },
        // Not named "__init__": pybind11 would take it for a constructor of its own and treat self as one.
        py::name("make_node"), py::is_method(cls));
    m.attr(kind.c_str()) = cls;
  }

  // Upstream's config dataclasses: keyword fields, read by the kind's registry factory when the node is made.
  const py::object object = py::module_::import("builtins").attr("object");
  py::object config_base = type("RetargeterConfig", py::make_tuple(object), py::dict(py::arg("__module__") = "teleopbench"));
  config_base.attr("__init__") = py::cpp_function(
      [](py::object self, py::kwargs kwargs) {
        for (auto item : kwargs) py::setattr(self, item.first, item.second);
      },
      py::name("set_fields"), py::is_method(config_base));  // not "__init__": see the kinds' classes above
  config_base.attr("__repr__") = py::cpp_function(
      [](py::object self) {
        return std::string(py::str(py::type::handle_of(self).attr("__name__"))) + "(" +
               std::string(py::str(self.attr("__dict__"))) + ")";
      },
      py::name("__repr__"), py::is_method(config_base));
  m.attr("RetargeterConfig") = config_base;
  for (const char* name :
       {"JointStateRetargeterConfig", "Se3RetargeterConfig", "GripperRetargeterConfig", "TriHandMotionControllerConfig",
        "LocomotionRootCmdRetargeterConfig", "LocomotionFixedRootCmdRetargeterConfig",
        "FootPedalRootCmdRetargeterConfig", "DexHandRetargeterConfig", "RateLimiterConfig",
        "JointLeadCompensatorConfig"}) {
    m.attr(name) = type(name, py::make_tuple(config_base), py::dict(py::arg("__module__") = "teleopbench"));
  }

  py::class_<NodeParameters>(m, "ParameterState",
                             "A node's live-tunable parameters (upstream's ParameterState); picked up at the next "
                             "compute")
      .def_property_readonly("name", [](const NodeParameters& p) { return p.state->name(); })
      .def("set", &NodeParameters::Set, py::arg("values"),
           "Requests new values {name: value}; all are checked first and nothing changes if one is invalid")
      .def("get", &NodeParameters::Get, py::arg("names"), "The named values, {name: value}")
      .def("get_all_values", &NodeParameters::GetAll, "Every value, {name: value}")
      .def("get_all_parameter_specs", &NodeParameters::Specs,
           "Every parameter's spec {name: {kind, description, default, min, max[, element_names]}}")
      .def("reset_to_defaults", [](NodeParameters& p) { p.state->ResetToDefaults(); })
      .def("save_to_file",
           [](const NodeParameters& p, const std::string& path) {
             pipeline::SaveParameterFile(*p.state, path);
             return true;
           },
           py::arg("path"), "Writes the saveable values as JSON {name: value}, atomically; returns True")
      .def("load_from_file",
           [](NodeParameters& p, const std::string& path) {
             pipeline::LoadParameterFile(*p.state, path);
             return true;
           },
           py::arg("path"), "Reads JSON {name: value} and requests its values, checked, all-or-nothing; returns True");

  py::class_<PyCombiner>(m, "OutputCombiner", "The named outputs of a pipeline, compiled into one graph")
      .def(py::init<const py::dict&>(), py::arg("outputs"))
      .def("output", &PyCombiner::Output, py::arg("name"))
      .def("__call__", &CallCombiner,
           "__call__(leaf_inputs=None, context=None, *, copy=True)\n"
           "One frame {leaf: {input: value}} -> {output: TensorGroup}. copy=False returns read-only views of the "
           "engine's output buffers, which the next compute overwrites")
      .def("execute_pipeline", &CallCombiner, "execute_pipeline(leaf_inputs=None, context=None, *, copy=True)")
      .def("compute_batch",
           [](PyCombiner& c, py::handle inputs, py::handle times_ns, py::handle reset, py::handle present,
              py::handle state) { return c.compiled().ComputeBatch(inputs, times_ns, reset, present, ReadState(state)); },
           py::arg("leaf_inputs"), py::arg("times_ns"), py::arg("reset") = py::none(), py::arg("present") = py::none(),
           py::arg("execution_state") = ExecutionState::kRunning,
           "N frames in one call: every input holds N frames, frame first; see README")
      .def("leaf_inputs",
           [](PyCombiner& c) {
             std::vector<std::pair<std::string, std::string>> out;
             for (const auto& leaf : c.graph().leaf_inputs()) out.emplace_back(leaf.node, leaf.input);
             return out;
           })
      .def("parameter_state", &PyCombiner::Parameters, py::arg("node"), "The ParameterState of a tunable node")
      .def("get_parameter",
           [](PyCombiner& c, const std::string& node, const std::string& name) {
             return ParameterToPython(c.Parameters(node).state->Get(name));
           },
           py::arg("node"), py::arg("name"))
      .def("set_parameters",
           [](PyCombiner& c, const std::string& node, const py::dict& values) { c.Parameters(node).Set(values); },
           py::arg("node"), py::arg("values"));

  m.def("load_pipeline",
        [](const std::string& path) { return std::make_unique<PyCombiner>(pipeline::LoadPipelineFile(path)); },
        py::arg("path"), "A pipeline file (YAML or JSON, README's format) compiled like an OutputCombiner");
  m.attr("KINDS") = tb::pipeline::NodeRegistry::Global().Kinds();
  BindRun(m);
}
