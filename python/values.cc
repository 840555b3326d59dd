#include "python/values.h"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>

#include "retarget/core/error.h"

namespace tb::python {
namespace py = pybind11;
using retarget::GroupBuffer;
using retarget::GroupType;
using retarget::SlotKind;
using retarget::SlotType;

std::string ValuePath::Text() const {
  std::string text = input != nullptr ? *input : std::string("value");
  if (slot != nullptr) text += " slot '" + *slot + "'";
  if (joint >= 0) text += " joints[" + std::to_string(joint) + "]";
  if (key != nullptr) text += std::string(" key '") + key + "'";
  return text;
}

std::string TypeName(py::handle value) { return py::str(py::type::handle_of(value).attr("__name__")); }

py::dtype NumpyDType(retarget::DType dtype) { return py::dtype(std::string(retarget::DTypeName(dtype))); }

py::str InternedStr(const std::string& text) {
  PyObject* str = PyUnicode_InternFromString(text.c_str());
  if (str == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(str);
}

PyObject* DictItem(PyObject* dict, const py::str& key) {
  PyObject* item = PyDict_GetItemWithError(dict, key.ptr());
  if (item == nullptr && PyErr_Occurred()) throw py::error_already_set();
  return item;
}

namespace {

// The keys of a joint-state record, interned once. Never freed: Python objects must not be released after the
// interpreter has gone, which a static's destructor would do.
struct RecordKeys {
  py::str device_id = InternedStr("device_id"), joints = InternedStr("joints");
  py::str sample_time_ns = InternedStr("sample_time_ns"), name = InternedStr("name");
  py::str position = InternedStr("position"), velocity = InternedStr("velocity"), effort = InternedStr("effort");
  py::str valid = InternedStr("valid");
};
const RecordKeys& Keys() {
  static const RecordKeys* keys = new RecordKeys();
  return *keys;
}

// Finds the values of `keys` in a small dict in one pass over it (found[k] is nullptr when key k is absent). Keys
// are first compared by identity: ours are interned, and so are the literal keys of the caller's code. Returns
// false when the dict holds a key that is not one of `keys`.
template <std::size_t N>
bool ReadKeys(PyObject* dict, const std::array<const py::str*, N>& keys, std::array<PyObject*, N>& found) {
  Py_ssize_t position = 0;
  PyObject* key = nullptr;
  PyObject* value = nullptr;
  while (PyDict_Next(dict, &position, &key, &value)) {
    std::size_t k = 0;
    while (k < N && keys[k]->ptr() != key) ++k;
    if (k == N && PyUnicode_Check(key)) {  // an equal str that is another object
      k = 0;
      while (k < N && PyUnicode_Compare(key, keys[k]->ptr()) != 0) ++k;
    }
    if (k == N) return false;
    found[k] = value;
  }
  return true;
}

// A dict had more keys than the known ones it holds: names the first unknown one.
[[noreturn]] void RefuseUnknownKey(PyObject* dict, const std::vector<const char*>& known, const ValuePath& at) {
  std::string list = "[";
  for (std::size_t i = 0; i < known.size(); ++i) list += std::string(i ? ", " : "") + known[i];
  list += "]";
  for (auto item : py::reinterpret_borrow<py::dict>(dict)) {
    const std::string key = py::str(item.first);
    bool is_known = false;
    for (const char* name : known) is_known = is_known || key == name;
    if (!is_known) TB_THROW(at.Text(), ": key '", key, "' is unknown; expected ", list);
  }
  TB_THROW(at.Text(), ": a key is unknown; expected ", list);  // unreachable for a real dict
}

bool IsNumpyScalar(py::handle value) {
  return py::isinstance(value, py::module_::import("numpy").attr("generic"));
}

// A numpy scalar as the Python scalar it holds (np.float32(1) -> 1.0), anything else unchanged.
py::object PlainScalar(py::handle value) {
  if (IsNumpyScalar(value)) return value.attr("item")();
  return py::reinterpret_borrow<py::object>(value);
}

double ReadFloat(py::handle raw, const ValuePath& at) {
  if (PyFloat_CheckExact(raw.ptr())) return PyFloat_AS_DOUBLE(raw.ptr());  // the common case, without a call
  const py::object value = PlainScalar(raw);
  // bool is an int in Python; a flag in a float slot is a mistake, as upstream's FloatType says.
  if (py::isinstance<py::bool_>(value) || !(py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value))) {
    TB_THROW(at.Text(), ": expected a float, got ", TypeName(raw));
  }
  return value.cast<double>();
}

std::int64_t ReadInt(py::handle raw, const ValuePath& at) {
  if (PyLong_CheckExact(raw.ptr())) {
    const long long number = PyLong_AsLongLong(raw.ptr());
    if (number == -1 && PyErr_Occurred()) {
      PyErr_Clear();
      TB_THROW(at.Text(), ": expected an int64, got an int beyond its range");
    }
    return number;
  }
  const py::object value = PlainScalar(raw);
  if (py::isinstance<py::bool_>(value) || !py::isinstance<py::int_>(value)) {
    TB_THROW(at.Text(), ": expected an int, got ", TypeName(raw));
  }
  return value.cast<std::int64_t>();
}

bool ReadBool(py::handle raw, const ValuePath& at) {
  if (raw.ptr() == Py_True) return true;
  if (raw.ptr() == Py_False) return false;
  const py::object value = PlainScalar(raw);
  if (!py::isinstance<py::bool_>(value)) TB_THROW(at.Text(), ": expected a bool, got ", TypeName(raw));
  return value.cast<bool>();
}

// A Python str into `out`, reusing its capacity (no allocation once names have been seen).
void AssignString(PyObject* text, std::string& out) {
  Py_ssize_t size = 0;
  const char* utf8 = PyUnicode_AsUTF8AndSize(text, &size);
  if (utf8 == nullptr) throw py::error_already_set();
  out.assign(utf8, static_cast<std::size_t>(size));
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? "," : "") + std::to_string(shape[i]);
  return out + "]";
}

std::vector<std::int64_t> ShapeOf(const py::array& array) {
  return std::vector<std::int64_t>(array.shape(), array.shape() + array.ndim());
}

bool SameShape(const py::array& array, const std::vector<std::int64_t>& shape) {
  if (array.ndim() != static_cast<py::ssize_t>(shape.size())) return false;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (array.shape(static_cast<py::ssize_t>(i)) != shape[i]) return false;
  }
  return true;
}

// Whether an array holds `dtype`'s numbers, whatever numpy calls the type (int64 is both `long` and `longlong`).
bool HasDType(const py::array& array, retarget::DType dtype) {
  const py::dtype expected =
      retarget::VisitDType(dtype, []<class T>(std::type_identity<T>) { return py::dtype::of<T>(); });
  return array.dtype().kind() == expected.kind() && array.dtype().itemsize() == expected.itemsize();
}

bool IsNativeOrder(const py::array& array) {
  static_assert(std::endian::native == std::endian::little, "the byte-order check below assumes a little-endian host");
  const char order = array.dtype().byteorder();
  return order == '=' || order == '|' || order == '<';
}

void WriteArray(GroupBuffer& buffer, std::size_t index, const SlotType& slot, py::handle value,
                const ValuePath& at) {
  const py::array array = CheckedArray(value, slot.dtype(), slot.shape(), at);
  const std::span<std::byte> out = buffer.mutable_array_bytes(index);
  std::memcpy(out.data(), array.data(), out.size());
}

void WriteJointState(GroupBuffer& buffer, std::size_t index, py::handle value, const ValuePath& at,
                     std::int64_t default_time_ns) {
  if (!PyDict_Check(value.ptr())) {
    TB_THROW(at.Text(), ": expected a joint-state record {\"device_id\": str, \"joints\": [{\"name\": str, "
                        "\"position\": float, ...}]}, got ",
             TypeName(value));
  }
  const RecordKeys& keys = Keys();
  std::array<PyObject*, 3> record{};  // joints, device_id, sample_time_ns
  if (!ReadKeys(value.ptr(), {&keys.joints, &keys.device_id, &keys.sample_time_ns}, record)) {
    RefuseUnknownKey(value.ptr(), {"device_id", "joints", "sample_time_ns"}, at);
  }
  auto [joints, device_id, sample_time] = record;
  if (joints == nullptr || !PyList_Check(joints)) TB_THROW(at.Key("joints").Text(), ": expected a list of joints");
  const auto num_joints = static_cast<std::size_t>(PyList_GET_SIZE(joints));
  TB_THROW_UNLESS(num_joints <= kMaxJointsPerFrame, at.Key("joints").Text(), ": at most ", kMaxJointsPerFrame,
                  " joints, got ", num_joints);
  if (device_id != nullptr && !PyUnicode_Check(device_id)) TB_THROW(at.Key("device_id").Text(), ": expected a str");

  JointStateFrame& frame = buffer.mutable_joint_state(index);
  if (device_id != nullptr) AssignString(device_id, frame.device_id);
  else frame.device_id.clear();
  frame.sample_time_ns = sample_time != nullptr ? ReadInt(sample_time, at.Key("sample_time_ns")) : default_time_ns;
  frame.arrival_time_ns = default_time_ns;
  frame.joints.resize(num_joints);
  for (std::size_t i = 0; i < num_joints; ++i) {
    const ValuePath joint_at = at.Joint(static_cast<std::ptrdiff_t>(i));
    PyObject* joint = PyList_GET_ITEM(joints, static_cast<Py_ssize_t>(i));
    if (!PyDict_Check(joint)) TB_THROW(joint_at.Text(), ": expected a dict {\"name\": str, \"position\": float}");
    std::array<PyObject*, 5> items{};  // name, position, velocity, effort, valid
    if (!ReadKeys(joint, {&keys.name, &keys.position, &keys.velocity, &keys.effort, &keys.valid}, items)) {
      RefuseUnknownKey(joint, {"name", "position", "velocity", "effort", "valid"}, joint_at);
    }
    auto [name, position, velocity, effort, valid] = items;
    if (name == nullptr || !PyUnicode_Check(name)) TB_THROW(joint_at.Key("name").Text(), ": expected a str");
    if (position == nullptr) TB_THROW(joint_at.Key("position").Text(), " is missing; expected a float");
    JointSample& sample = frame.joints[i];
    AssignString(name, sample.name);
    sample.position = ReadFloat(position, joint_at.Key("position"));
    sample.has_velocity = velocity != nullptr;
    sample.velocity = velocity != nullptr ? ReadFloat(velocity, joint_at.Key("velocity")) : 0.0;
    sample.has_effort = effort != nullptr;
    sample.effort = effort != nullptr ? ReadFloat(effort, joint_at.Key("effort")) : 0.0;
    sample.valid = valid != nullptr ? ReadBool(valid, joint_at.Key("valid")) : true;
  }
}

void WriteSlot(GroupBuffer& buffer, std::size_t index, py::handle value, const ValuePath& group_at,
               std::int64_t default_time_ns) {
  const SlotType& slot = buffer.type().slot(index);
  const ValuePath at = group_at.Slot(slot.name());
  switch (slot.kind()) {
    case SlotKind::kFloat: buffer.set_float(index, ReadFloat(value, at)); break;
    case SlotKind::kInt: buffer.set_int(index, ReadInt(value, at)); break;
    case SlotKind::kBool: buffer.set_bool(index, ReadBool(value, at)); break;
    case SlotKind::kArray: WriteArray(buffer, index, slot, value, at); break;
    case SlotKind::kJointStateFrame: WriteJointState(buffer, index, value, at, default_time_ns); break;
  }
}

}  // namespace

py::array CheckedArray(py::handle value, retarget::DType dtype, const std::vector<std::int64_t>& shape,
                       const ValuePath& at) {
  const std::string_view dtype_name = retarget::DTypeName(dtype);
  auto expected = [&] { return std::string(dtype_name) + ShapeText(shape); };
  auto numpy = [] { return py::module_::import("numpy"); };
  // (Not a default-constructed py::array: that would be a new empty numpy array, made and dropped every frame.)
  py::array array = [&]() -> py::array {
    if (py::isinstance<py::array>(value)) return py::reinterpret_borrow<py::array>(value);
    // A list has no dtype: it is converted to the slot's (and refused if numpy cannot).
    if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
      return numpy().attr("asarray")(value, py::arg("dtype") = std::string(dtype_name));
    }
    TB_THROW(at.Text(), ": expected ", expected(), " (a numpy array or a list), got ", TypeName(value));
  }();
  if (!HasDType(array, dtype)) {
    TB_THROW(at.Text(), ": expected ", expected(), ", got a ", std::string(py::str(array.dtype())),
             ShapeText(ShapeOf(array)), " array");
  }
  if (!SameShape(array, shape)) TB_THROW(at.Text(), ": expected ", expected(), ", got shape ", ShapeText(ShapeOf(array)));
  // Byte order and layout: anything numpy can give, copied to native C order first when it is not already.
  if (!IsNativeOrder(array) || !(array.flags() & py::array::c_style)) {
    array = numpy().attr("ascontiguousarray")(array, py::arg("dtype") = std::string(dtype_name));
  }
  return array;
}

std::vector<py::str> SlotKeys(const GroupType& type) {
  std::vector<py::str> keys;
  for (const SlotType& slot : type.slots()) keys.push_back(InternedStr(slot.name()));
  return keys;
}

void WriteGroup(GroupBuffer& buffer, const GroupType& type, const std::vector<py::str>& slot_keys, py::handle value,
                const std::string& where, std::int64_t default_time_ns) {
  buffer.set_absent();
  if (value.is_none()) return;
  const ValuePath at{&where};
  // A dict is a record for a one-record group (a joint-state source's input), else slot name -> value.
  const bool single_record = type.size() == 1 && type.slot(0).kind() == SlotKind::kJointStateFrame;
  if (single_record && PyDict_Check(value.ptr())) {
    WriteSlot(buffer, 0, value, at, default_time_ns);
    return;
  }
  if (PyDict_Check(value.ptr())) {
    std::size_t found = 0;
    for (std::size_t i = 0; i < type.size(); ++i) {
      PyObject* item = DictItem(value.ptr(), slot_keys[i]);
      if (item == nullptr) continue;
      ++found;
      WriteSlot(buffer, i, item, at, default_time_ns);
    }
    if (found != type.size() || static_cast<std::size_t>(PyDict_Size(value.ptr())) != found) {
      buffer.set_absent();
      for (auto item : py::reinterpret_borrow<py::dict>(value)) {
        const std::string key = py::str(item.first);
        if (!type.FindSlot(key)) {
          TB_THROW(where, ": slot '", key, "' is unknown; the slots are ", FormatNameList(type.SlotNames()));
        }
      }
      for (std::size_t i = 0; i < type.size(); ++i) {
        if (PyDict_GetItemString(value.ptr(), type.slot(i).name().c_str()) == nullptr) {
          TB_THROW(where, ": slot '", type.slot(i).name(), "' is missing; a group is given whole (", type.Describe(),
                   ") or as None");
        }
      }
    }
    return;
  }
  if (const TensorGroupView group = ReadTensorGroup(value); group.is_group) {
    if (!group.present) return;
    TB_THROW_UNLESS(!group.is_batch, where, ": expected one frame's group, got TensorGroup '", group.name,
                    "' of a batch");
    TB_THROW_UNLESS(group.values.size() == type.size(), where, ": expected a group of ", type.size(), " slots (",
                    type.Describe(), "), got a TensorGroup '", group.name, "' of ", group.values.size());
    for (std::size_t i = 0; i < type.size(); ++i) WriteSlot(buffer, i, group.values[i], at, default_time_ns);
    return;
  }
  if (type.size() == 1) {
    WriteSlot(buffer, 0, value, at, default_time_ns);
    return;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    const auto items = py::reinterpret_borrow<py::sequence>(value);
    TB_THROW_UNLESS(items.size() == type.size(), where, ": expected ", type.size(), " slot values (", type.Describe(),
                    "), got ", items.size());
    for (std::size_t i = 0; i < type.size(); ++i) WriteSlot(buffer, i, items[i], at, default_time_ns);
    return;
  }
  TB_THROW(where, ": expected a dict of slot name to value, a list of ", type.size(), " values or None (",
           type.Describe(), "), got ", TypeName(value));
}

py::object ScalarValue(const GroupBuffer& buffer, std::size_t index) {
  switch (buffer.type().slot(index).kind()) {
    case SlotKind::kFloat: return py::reinterpret_steal<py::object>(PyFloat_FromDouble(buffer.float_at(index)));
    case SlotKind::kInt: return py::int_(buffer.int_at(index));
    case SlotKind::kBool: return py::bool_(buffer.bool_at(index));
    case SlotKind::kArray: break;
    case SlotKind::kJointStateFrame: {
      const JointStateFrame& frame = buffer.joint_state(index);
      py::list joints;
      for (const JointSample& sample : frame.joints) {
        py::dict joint;
        joint["name"] = sample.name;
        joint["position"] = sample.position;
        if (sample.has_velocity) joint["velocity"] = sample.velocity;
        if (sample.has_effort) joint["effort"] = sample.effort;
        joint["valid"] = sample.valid;
        joints.append(joint);
      }
      py::dict record;
      record["device_id"] = frame.device_id;
      record["joints"] = joints;
      record["sample_time_ns"] = frame.sample_time_ns;
      return record;
    }
  }
  TB_THROW("slot '", buffer.type().slot(index).name(), "' is an array, not a scalar");
}

OutputReader::OutputReader(const std::string& name, const GroupBuffer& buffer, py::object owner)
    : key_(InternedStr(name)), buffer_(&buffer), names_(buffer.type().name(), buffer.type().SlotNames()) {
  const GroupType& type = buffer.type();
  slots_.resize(type.size());
  for (std::size_t i = 0; i < type.size(); ++i) {
    const SlotType& slot = type.slot(i);
    if (slot.kind() != SlotKind::kArray) continue;
    SlotReader& reader = slots_[i];
    reader.dtype = NumpyDType(slot.dtype());
    reader.shape.assign(slot.shape().begin(), slot.shape().end());
    // A view of the buffer that keeps `owner` (and so the buffer) alive for as long as Python holds it. Read-only:
    // writing to it would change the engine's state behind its back.
    py::array view(reader.dtype, reader.shape, {}, buffer.array_bytes(i).data(), owner);
    view.attr("setflags")(py::arg("write") = false);
    reader.view = std::move(view);
  }
}

py::object OutputReader::Read(bool copy) const {
  if (!buffer_->present()) return MakeTensorGroup(names_, py::tuple(), false, py::none());
  const std::size_t num_slots = slots_.size();
  py::tuple values(num_slots);
  for (std::size_t i = 0; i < num_slots; ++i) {
    const SlotReader& slot = slots_[i];
    if (!slot.view) {
      values[i] = ScalarValue(*buffer_, i);
    } else if (copy) {
      py::array array(slot.dtype, slot.shape);
      const std::span<const std::byte> bytes = buffer_->array_bytes(i);
      std::memcpy(array.mutable_data(), bytes.data(), bytes.size());
      values[i] = std::move(array);
    } else {
      values[i] = slot.view;
    }
  }
  return MakeTensorGroup(names_, std::move(values), true, py::none());
}

}  // namespace tb::python
