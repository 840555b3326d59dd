#include "python/combiner.h"

#include <pybind11/numpy.h>

#include <chrono>
#include <cstring>
#include <span>
#include <utility>

#include "retarget/core/error.h"

namespace tb::python {
namespace py = pybind11;
using retarget::ComputeContext;
using retarget::DType;
using retarget::Graph;
using retarget::GroupBuffer;
using retarget::GroupType;
using retarget::SlotKind;
using retarget::SlotType;

std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

namespace {

// The Python object that owns a graph on behalf of the views of its buffers.
py::capsule GraphOwner(const std::shared_ptr<Graph>& graph) {
  return py::capsule(new std::shared_ptr<Graph>(graph),
                     [](void* owned) { delete static_cast<std::shared_ptr<Graph>*>(owned); });
}

std::vector<std::string> Strings(py::handle dict) {
  std::vector<std::string> keys;
  for (auto item : py::reinterpret_borrow<py::dict>(dict)) keys.push_back(py::str(item.first));
  return keys;
}

}  // namespace

CompiledGraph::CompiledGraph(Graph graph) : graph_(std::make_shared<Graph>(std::move(graph))) {
  const auto& leaf_inputs = graph_->leaf_inputs();
  for (std::size_t i = 0; i < leaf_inputs.size(); ++i) {
    const Graph::LeafInput& input = leaf_inputs[i];
    auto leaf = std::find_if(leaves_.begin(), leaves_.end(), [&](const LeafNodePlan& l) { return l.name == input.node; });
    if (leaf == leaves_.end()) {
      leaves_.push_back(LeafNodePlan{InternedStr(input.node), input.node, {}});
      leaf = leaves_.end() - 1;
    }
    leaf->inputs.push_back(LeafInputPlan{InternedStr(input.input), i,
                                         "leaf '" + input.node + "' input '" + input.input + "'",
                                         SlotKeys(input.spec->type)});
  }
  const py::capsule owner = GraphOwner(graph_);
  outputs_.reserve(graph_->num_outputs());
  for (std::size_t i = 0; i < graph_->num_outputs(); ++i) {
    const retarget::GraphOutputId id{i};
    outputs_.emplace_back(graph_->output_name(id), graph_->output(id), owner);
  }
}

void CompiledGraph::SetInputsAbsent() {
  for (std::size_t i = 0; i < graph_->leaf_inputs().size(); ++i) graph_->leaf_input({i}).set_absent();
}

template <typename Write>
void CompiledGraph::ForEachGivenInput(py::handle leaf_inputs, Write&& write) {
  if (leaf_inputs.is_none()) return;
  if (!PyDict_Check(leaf_inputs.ptr())) {
    throw py::type_error("expected the leaf inputs as a dict {leaf name: {input name: value}}");
  }
  Py_ssize_t leaves_given = 0;
  for (const LeafNodePlan& leaf : leaves_) {
    PyObject* inputs = DictItem(leaf_inputs.ptr(), leaf.key);
    if (inputs == nullptr) continue;
    ++leaves_given;
    if (!PyDict_Check(inputs)) throw py::type_error("leaf '" + leaf.name + "': expected a dict {input name: value}");
    Py_ssize_t inputs_given = 0;
    for (const LeafInputPlan& input : leaf.inputs) {
      PyObject* value = DictItem(inputs, input.key);
      if (value == nullptr) continue;
      ++inputs_given;
      write(input, value);
    }
    if (inputs_given != PyDict_Size(inputs)) {
      for (const std::string& name : Strings(inputs)) graph_->FindLeafInput(leaf.name, name);  // throws for the unknown
    }
  }
  if (leaves_given != PyDict_Size(leaf_inputs.ptr())) {
    std::vector<std::string> names;
    for (const LeafNodePlan& leaf : leaves_) names.push_back(leaf.name);
    for (const std::string& name : Strings(leaf_inputs)) {
      TB_THROW_UNLESS(std::find(names.begin(), names.end(), name) != names.end(), "leaf '", name,
                      "' is not a leaf node of this pipeline; the leaf nodes are ", FormatNameList(names));
    }
  }
}

py::dict CompiledGraph::Compute(py::handle leaf_inputs, const std::optional<FrameContext>& context, bool copy) {
  ComputeContext frame;
  if (context) {
    frame.graph_time = context->graph_time;
    frame.reset = context->reset;
    frame.execution_state = context->execution_state;
  } else {
    const std::int64_t now = MonotonicNs();
    frame.graph_time = {now, now};
  }
  // A frame that failed part-way may have left inputs written: every frame starts from absent ones.
  SetInputsAbsent();
  ForEachGivenInput(leaf_inputs, [&](const LeafInputPlan& input, PyObject* value) {
    WriteGroup(graph_->leaf_input({input.index}), graph_->leaf_inputs()[input.index].spec->type, input.slot_keys,
               value, input.where, frame.graph_time.sim_time_ns);
  });
  graph_->Compute(frame);
  py::dict out;
  for (const OutputReader& output : outputs_) {
    if (PyDict_SetItem(out.ptr(), output.key().ptr(), output.Read(copy).ptr()) != 0) throw py::error_already_set();
  }
  return out;
}

// ---- batches ----

namespace {

// Checks a batch of one scalar slot: N numbers, converted to the slot's storage type.
py::array ScalarColumn(py::handle value, const SlotType& slot, std::size_t num_frames, const ValuePath& at) {
  const char* accepted = slot.kind() == SlotKind::kFloat ? "fiu" : slot.kind() == SlotKind::kInt ? "iu" : "b";
  const char* dtype = slot.kind() == SlotKind::kFloat ? "float64" : slot.kind() == SlotKind::kInt ? "int64" : "bool";
  const py::array given = py::module_::import("numpy").attr("asarray")(value);
  const char kind = given.dtype().kind();
  if (std::strchr(accepted, kind) == nullptr || given.ndim() != 1 ||
      given.shape(0) != static_cast<py::ssize_t>(num_frames)) {
    TB_THROW(at.Text(), ": expected ", num_frames, " ", slot.DescribeType(), " values (an array [", num_frames,
             "]), got a ", std::string(py::str(given.dtype())), " array of shape ",
             std::string(py::str(py::tuple(given.attr("shape")))));
  }
  return py::module_::import("numpy").attr("ascontiguousarray")(given, py::arg("dtype") = dtype);
}

// A joint-state batch: names once, then per frame J positions (and velocities, efforts, valid flags).
struct JointStateColumns {
  std::string device_id;
  std::vector<std::string> joint_names;
  // Null objects when not given (a default py::array is not null: it is an empty array).
  py::object positions, velocities, efforts, valid, sample_time_ns;
};

py::object JointMatrix(py::handle record, const char* key, DType dtype, std::size_t frames, std::size_t joints,
                      const ValuePath& at) {
  PyObject* value = DictItem(record.ptr(), InternedStr(key));
  if (value == nullptr) return py::object();
  if (dtype == DType::kUInt8) {  // valid flags: bool[N, J]
    const py::array given = py::module_::import("numpy").attr("asarray")(py::handle(value));
    TB_THROW_UNLESS(given.dtype().kind() == 'b' && given.ndim() == 2 &&
                        given.shape(0) == static_cast<py::ssize_t>(frames) &&
                        given.shape(1) == static_cast<py::ssize_t>(joints),
                    at.Key(key).Text(), ": expected bool[", frames, ",", joints, "], got a ",
                    std::string(py::str(given.dtype())), " array of shape ",
                    std::string(py::str(py::tuple(given.attr("shape")))));
    return py::module_::import("numpy").attr("ascontiguousarray")(given);
  }
  const std::vector<std::int64_t> shape{static_cast<std::int64_t>(frames), static_cast<std::int64_t>(joints)};
  return CheckedArray(value, dtype, shape, at.Key(key));
}

JointStateColumns ReadJointStateColumns(py::handle value, std::size_t frames, const ValuePath& at) {
  TB_THROW_UNLESS(PyDict_Check(value.ptr()), at.Text(), ": expected a joint-state batch {\"joint_names\": [str], "
                  "\"positions\": float[N, J], ...}, got ", TypeName(value));
  static const std::vector<std::string> kKeys = {"device_id", "joint_names", "positions", "velocities",
                                                 "efforts",   "valid",       "sample_time_ns"};
  for (const std::string& key : Strings(value)) {
    TB_THROW_UNLESS(std::find(kKeys.begin(), kKeys.end(), key) != kKeys.end(), at.Text(), ": key '", key,
                    "' is unknown; expected ", FormatNameList(kKeys));
  }
  JointStateColumns columns;
  const py::dict record = py::reinterpret_borrow<py::dict>(value);
  TB_THROW_UNLESS(record.contains("joint_names"), at.Key("joint_names").Text(), " is missing; expected a list of str");
  for (py::handle name : py::reinterpret_borrow<py::sequence>(record["joint_names"])) {
    TB_THROW_UNLESS(py::isinstance<py::str>(name), at.Key("joint_names").Text(), ": expected a list of str");
    columns.joint_names.push_back(name.cast<std::string>());
  }
  TB_THROW_UNLESS(columns.joint_names.size() <= kMaxJointsPerFrame, at.Key("joint_names").Text(), ": at most ",
                  kMaxJointsPerFrame, " joints, got ", columns.joint_names.size());
  if (record.contains("device_id")) {
    TB_THROW_UNLESS(py::isinstance<py::str>(record["device_id"]), at.Key("device_id").Text(), ": expected a str");
    columns.device_id = record["device_id"].cast<std::string>();
  }
  const std::size_t joints = columns.joint_names.size();
  TB_THROW_UNLESS(record.contains("positions"), at.Key("positions").Text(), " is missing; expected float64[", frames,
                  ",", joints, "]");
  columns.positions = JointMatrix(value, "positions", DType::kFloat64, frames, joints, at);
  columns.velocities = JointMatrix(value, "velocities", DType::kFloat64, frames, joints, at);
  columns.efforts = JointMatrix(value, "efforts", DType::kFloat64, frames, joints, at);
  columns.valid = JointMatrix(value, "valid", DType::kUInt8, frames, joints, at);
  if (record.contains("sample_time_ns")) {
    columns.sample_time_ns = CheckedArray(record["sample_time_ns"], DType::kInt64,
                                          {static_cast<std::int64_t>(frames)}, at.Key("sample_time_ns"));
  }
  return columns;
}

// One leaf input's N frames, checked and laid out so that a frame is written without touching Python.
struct BatchFeed {
  struct Column {  // an array, float, int or bool slot: frame f's value at data + f * row_bytes
    std::size_t slot;
    SlotKind kind;
    const std::byte* data;
    std::size_t row_bytes;
  };
  struct JointColumns {  // a joint-state slot: frame f's joint j at [f * joints + j]
    std::size_t slot;
    std::size_t joints;
    const double* positions;
    const double* velocities;  // nullptr: not given
    const double* efforts;
    const std::uint8_t* valid;
    const std::int64_t* sample_time_ns;
  };
  GroupBuffer* buffer;
  const std::uint8_t* present;  // frame f is absent when present[f] is 0; nullptr: present in every frame
  std::vector<Column> columns;
  std::vector<JointColumns> joint_columns;
  std::vector<py::object> arrays;  // keeps every column's data alive
};

template <typename T>
const T* DataOf(const py::object& array) {
  return array ? static_cast<const T*>(py::reinterpret_borrow<py::array>(array).data()) : nullptr;
}

void AddSlot(BatchFeed& feed, std::size_t index, py::handle value, std::size_t frames, const ValuePath& group_at) {
  const SlotType& slot = feed.buffer->type().slot(index);
  const ValuePath at = group_at.Slot(slot.name());
  if (slot.kind() == SlotKind::kJointStateFrame) {
    const JointStateColumns columns = ReadJointStateColumns(value, frames, at);
    // The names are the same in every frame: written once, here.
    JointStateFrame& frame = feed.buffer->mutable_joint_state(index);
    frame.device_id = columns.device_id;
    frame.joints.resize(columns.joint_names.size());
    for (std::size_t j = 0; j < frame.joints.size(); ++j) frame.joints[j].name = columns.joint_names[j];
    feed.joint_columns.push_back({index, columns.joint_names.size(), DataOf<double>(columns.positions),
                                  DataOf<double>(columns.velocities), DataOf<double>(columns.efforts),
                                  DataOf<std::uint8_t>(columns.valid), DataOf<std::int64_t>(columns.sample_time_ns)});
    for (const py::object& array : {columns.positions, columns.velocities, columns.efforts, columns.valid,
                                    columns.sample_time_ns}) {
      if (array) feed.arrays.push_back(array);
    }
    return;
  }
  const py::array column = [&] {
    if (slot.kind() != SlotKind::kArray) return ScalarColumn(value, slot, frames, at);
    std::vector<std::int64_t> shape{static_cast<std::int64_t>(frames)};
    shape.insert(shape.end(), slot.shape().begin(), slot.shape().end());
    return CheckedArray(value, slot.dtype(), shape, at);
  }();
  // One frame's bytes: the slot's elements (float, int and bool columns hold one each).
  const std::size_t row_bytes = static_cast<std::size_t>(slot.num_elements() * column.itemsize());
  feed.columns.push_back({index, slot.kind(), static_cast<const std::byte*>(column.data()), row_bytes});
  feed.arrays.push_back(column);
}

// A leaf input's batch value in the forms WriteGroup takes for one frame: a dict of slot name to column, a list of
// columns in slot order, or, for a one-slot group, the column itself.
BatchFeed MakeFeed(GroupBuffer& buffer, py::handle value, const std::string& where, std::size_t frames) {
  const GroupType& type = buffer.type();
  BatchFeed feed{&buffer, nullptr, {}, {}, {}};
  const ValuePath at{&where};
  const bool single_record = type.size() == 1 && type.slot(0).kind() == SlotKind::kJointStateFrame;
  if (PyDict_Check(value.ptr()) && !single_record) {
    const std::vector<std::string> keys = Strings(value);
    for (const std::string& key : keys) {
      TB_THROW_UNLESS(type.FindSlot(key), where, ": slot '", key, "' is unknown; the slots are ",
                      FormatNameList(type.SlotNames()));
    }
    for (std::size_t i = 0; i < type.size(); ++i) {
      PyObject* column = PyDict_GetItemString(value.ptr(), type.slot(i).name().c_str());
      TB_THROW_UNLESS(column != nullptr, where, ": slot '", type.slot(i).name(), "' is missing; a batch gives every "
                      "slot (", type.Describe(), ")");
      AddSlot(feed, i, column, frames, at);
    }
  } else if (type.size() == 1) {
    AddSlot(feed, 0, value, frames, at);
  } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    const auto items = py::reinterpret_borrow<py::sequence>(value);
    TB_THROW_UNLESS(items.size() == type.size(), where, ": expected ", type.size(), " slot columns (",
                    type.Describe(), "), got ", items.size());
    for (std::size_t i = 0; i < type.size(); ++i) AddSlot(feed, i, items[i], frames, at);
  } else {
    TB_THROW(where, ": expected a dict of slot name to column or a list of ", type.size(), " columns (",
             type.Describe(), "), got ", TypeName(value));
  }
  return feed;
}

void WriteFrame(const BatchFeed& feed, std::size_t frame, std::int64_t time_ns) {
  if (feed.present != nullptr && feed.present[frame] == 0) return;  // absent in this frame
  GroupBuffer& buffer = *feed.buffer;
  buffer.set_present();
  for (const BatchFeed::Column& column : feed.columns) {
    const std::byte* row = column.data + frame * column.row_bytes;
    switch (column.kind) {
      case SlotKind::kArray: std::memcpy(buffer.mutable_array_bytes(column.slot).data(), row, column.row_bytes); break;
      case SlotKind::kFloat: buffer.set_float(column.slot, *reinterpret_cast<const double*>(row)); break;
      case SlotKind::kInt: buffer.set_int(column.slot, *reinterpret_cast<const std::int64_t*>(row)); break;
      case SlotKind::kBool: buffer.set_bool(column.slot, *row != std::byte{0}); break;
      case SlotKind::kJointStateFrame: break;  // in joint_columns
    }
  }
  for (const BatchFeed::JointColumns& columns : feed.joint_columns) {
    JointStateFrame& state = buffer.mutable_joint_state(columns.slot);
    state.sample_time_ns = columns.sample_time_ns != nullptr ? columns.sample_time_ns[frame] : time_ns;
    state.arrival_time_ns = time_ns;
    const std::size_t row = frame * columns.joints;
    for (std::size_t j = 0; j < columns.joints; ++j) {
      JointSample& sample = state.joints[j];
      sample.position = columns.positions[row + j];
      sample.has_velocity = columns.velocities != nullptr;
      sample.velocity = columns.velocities != nullptr ? columns.velocities[row + j] : 0.0;
      sample.has_effort = columns.efforts != nullptr;
      sample.effort = columns.efforts != nullptr ? columns.efforts[row + j] : 0.0;
      sample.valid = columns.valid == nullptr || columns.valid[row + j] != 0;
    }
  }
}

// One output's N frames: a zeroed column per slot and the frames in which the group was present.
struct BatchResult {
  const OutputReader* reader;
  std::vector<py::array> columns;
  std::vector<std::byte*> data;
  py::array present;

  BatchResult(const OutputReader& output, std::size_t frames)
      : reader(&output), present(py::module_::import("numpy").attr("zeros")(frames, py::arg("dtype") = "bool")) {
    const py::module_ numpy = py::module_::import("numpy");
    const GroupType& type = output.buffer().type();
    for (std::size_t i = 0; i < type.size(); ++i) {
      const SlotType& slot = type.slot(i);
      py::list shape;
      shape.append(frames);
      py::object dtype;
      switch (slot.kind()) {
        case SlotKind::kArray:
          for (std::int64_t extent : slot.shape()) shape.append(extent);
          dtype = NumpyDType(slot.dtype());
          break;
        case SlotKind::kFloat: dtype = py::str("float64"); break;
        case SlotKind::kInt: dtype = py::str("int64"); break;
        case SlotKind::kBool: dtype = py::str("bool"); break;
        case SlotKind::kJointStateFrame:
          TB_THROW("compute_batch: output '", std::string(py::str(output.key())), "' slot '", slot.name(),
                   "' is a joint-state record; a batch returns arrays only (use the one-frame call)");
      }
      columns.push_back(numpy.attr("zeros")(py::tuple(shape), py::arg("dtype") = dtype));
      data.push_back(static_cast<std::byte*>(columns.back().mutable_data()));
    }
  }

  void Record(std::size_t frame) {
    const GroupBuffer& buffer = reader->buffer();
    if (!buffer.present()) return;
    static_cast<std::uint8_t*>(present.mutable_data())[frame] = 1;
    for (std::size_t i = 0; i < columns.size(); ++i) {
      switch (buffer.type().slot(i).kind()) {
        case SlotKind::kArray: {
          const std::span<const std::byte> bytes = buffer.array_bytes(i);
          std::memcpy(data[i] + frame * bytes.size(), bytes.data(), bytes.size());
          break;
        }
        case SlotKind::kFloat: reinterpret_cast<double*>(data[i])[frame] = buffer.float_at(i); break;
        case SlotKind::kInt: reinterpret_cast<std::int64_t*>(data[i])[frame] = buffer.int_at(i); break;
        case SlotKind::kBool: reinterpret_cast<std::uint8_t*>(data[i])[frame] = buffer.bool_at(i) ? 1 : 0; break;
        case SlotKind::kJointStateFrame: break;  // refused when the result was made
      }
    }
  }
};

}  // namespace

py::dict CompiledGraph::ComputeBatch(py::handle leaf_inputs, py::handle times_ns, py::handle reset,
                                     py::handle present, retarget::ExecutionState execution_state) {
  const py::array times_given = py::module_::import("numpy").attr("asarray")(times_ns);
  TB_THROW_UNLESS(times_given.ndim() == 1 && std::strchr("iu", times_given.dtype().kind()) != nullptr,
                  "compute_batch: times_ns: expected an integer array [N] of graph times in ns, got a ",
                  std::string(py::str(times_given.dtype())), " array of shape ",
                  std::string(py::str(py::tuple(times_given.attr("shape")))));
  const std::size_t frames = static_cast<std::size_t>(times_given.shape(0));
  const py::array times = CheckedArray(
      py::module_::import("numpy").attr("asarray")(times_given, py::arg("dtype") = "int64"), DType::kInt64,
      {static_cast<std::int64_t>(frames)}, ValuePath{});
  py::object resets;  // null when not given (a default py::array would be an empty array, not null)
  if (!reset.is_none()) {
    static const std::string kResetName = "compute_batch: reset";
    static const SlotType kResetSlot = SlotType::Bool("reset");
    resets = ScalarColumn(reset, kResetSlot, frames, ValuePath{&kResetName});
  }

  SetInputsAbsent();
  std::vector<BatchFeed> feeds;
  ForEachGivenInput(leaf_inputs, [&](const LeafInputPlan& input, PyObject* value) {
    if (value == Py_None) return;  // absent in every frame
    feeds.push_back(MakeFeed(graph_->leaf_input({input.index}), value, input.where, frames));
  });
  // Masks of the frames in which an input is present (an untracked hand, a dropped sample), shaped like leaf_inputs.
  std::vector<py::array> masks;
  static const SlotType kPresentSlot = SlotType::Bool("present");
  ForEachGivenInput(present, [&](const LeafInputPlan& input, PyObject* value) {
    const std::string where = "compute_batch: present: " + input.where;
    const GroupBuffer* buffer = &graph_->leaf_input({input.index});
    auto feed = std::find_if(feeds.begin(), feeds.end(), [&](const BatchFeed& f) { return f.buffer == buffer; });
    TB_THROW_UNLESS(feed != feeds.end(), where, ": leaf_inputs gives no values for it");
    masks.push_back(ScalarColumn(value, kPresentSlot, frames, ValuePath{&where}));
    feed->present = static_cast<const std::uint8_t*>(masks.back().data());
  });
  std::vector<BatchResult> results;
  results.reserve(outputs_.size());
  for (const OutputReader& output : outputs_) results.emplace_back(output, frames);

  const auto* time_data = static_cast<const std::int64_t*>(times.data());
  const auto* reset_data =
      resets ? static_cast<const std::uint8_t*>(py::reinterpret_borrow<py::array>(resets).data()) : nullptr;
  {
    py::gil_scoped_release no_python;  // nothing below touches a Python object
    for (std::size_t frame = 0; frame < frames; ++frame) {
      SetInputsAbsent();
      for (const BatchFeed& feed : feeds) WriteFrame(feed, frame, time_data[frame]);
      ComputeContext context;
      context.graph_time = {time_data[frame], time_data[frame]};
      context.reset = reset_data != nullptr && reset_data[frame] != 0;
      context.execution_state = execution_state;
      graph_->Compute(context);
      for (BatchResult& result : results) result.Record(frame);
    }
  }

  py::dict out;
  for (BatchResult& result : results) {
    py::tuple values(result.columns.size());
    for (std::size_t i = 0; i < result.columns.size(); ++i) values[i] = result.columns[i];
    // A batch's group is never "none": its columns are there, and frames_present says which rows hold values.
    out[result.reader->key()] = MakeTensorGroup(result.reader->names(), std::move(values), true, result.present);
  }
  return out;
}

}  // namespace tb::python
