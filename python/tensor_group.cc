#include "python/tensor_group.h"

#include <string>

#include "retarget/core/error.h"

namespace tb::python {
namespace py = pybind11;

namespace {

// One group: references to its output's names (a tuple made once), its slot values and a batch's mask.
struct TensorGroupObject {
  PyObject_HEAD
  PyObject* names;           // (name, slot names tuple, {slot name: index})
  PyObject* values;          // tuple, one per slot
  PyObject* frames_present;  // bool[N] after a batch, else None
  bool present;
};

// Set once by AddTensorGroupType; never freed (the module keeps them for the interpreter's life).
PyTypeObject* group_type = nullptr;
PyObject* error_type = nullptr;

TensorGroupObject* AsGroup(PyObject* self) { return reinterpret_cast<TensorGroupObject*>(self); }
PyObject* NameOf(PyObject* self) { return PyTuple_GET_ITEM(AsGroup(self)->names, 0); }
PyObject* SlotNamesOf(PyObject* self) { return PyTuple_GET_ITEM(AsGroup(self)->names, 1); }
std::string Text(PyObject* str) { return py::str(py::handle(str)).cast<std::string>(); }

std::string SlotList(PyObject* self) {
  std::vector<std::string> names;
  for (py::handle name : py::reinterpret_borrow<py::tuple>(SlotNamesOf(self))) names.push_back(py::str(name));
  return FormatNameList(names);
}

void Dealloc(PyObject* self) {
  Py_XDECREF(AsGroup(self)->names);
  Py_XDECREF(AsGroup(self)->values);
  Py_XDECREF(AsGroup(self)->frames_present);
  PyTypeObject* type = Py_TYPE(self);
  type->tp_free(self);
  Py_DECREF(type);  // a heap type's instances own a reference to it
}

Py_ssize_t Length(PyObject* self) { return PyTuple_GET_SIZE(SlotNamesOf(self)); }

// Slot `index` (0 <= index < the slot count, else IndexError), or the error of reading an absent group.
PyObject* ItemAt(PyObject* self, Py_ssize_t index) {
  const Py_ssize_t num_slots = Length(self);
  if (index < 0 || index >= num_slots) {
    const std::string message = "group '" + Text(NameOf(self)) + "' has " + std::to_string(num_slots) + " slots";
    PyErr_SetString(PyExc_IndexError, message.c_str());
    return nullptr;
  }
  if (!AsGroup(self)->present) {
    // upstream: "Cannot read from absent OptionalTensorGroup" (a ValueError, as teleopbench.Error is).
    const std::string message = "cannot read from absent group '" + Text(NameOf(self)) + "'";
    PyErr_SetString(error_type, message.c_str());
    return nullptr;
  }
  PyObject* value = PyTuple_GET_ITEM(AsGroup(self)->values, index);
  Py_INCREF(value);
  return value;
}

PyObject* GetItem(PyObject* self, PyObject* key) {
  Py_ssize_t index = 0;
  if (PyUnicode_Check(key)) {
    PyObject* found = PyDict_GetItemWithError(PyTuple_GET_ITEM(AsGroup(self)->names, 2), key);
    if (found == nullptr) {
      if (!PyErr_Occurred()) {
        const std::string message = "group '" + Text(NameOf(self)) + "' has no slot '" + Text(key) +
                                    "'; the slots are " + SlotList(self);
        PyErr_SetString(PyExc_KeyError, message.c_str());
      }
      return nullptr;
    }
    index = PyLong_AsSsize_t(found);
  } else {
    index = PyNumber_AsSsize_t(key, PyExc_IndexError);
    if (index == -1 && PyErr_Occurred()) return nullptr;
    if (index < 0) index += Length(self);
  }
  return ItemAt(self, index);
}

// Iteration over the slot values, in order: upstream's group is a Python class whose __getitem__ indexes a list, so
// `for value in group` and `position, orientation = group` work there through the sequence protocol.
PyObject* Iterate(PyObject* self) { return PySeqIter_New(self); }

PyObject* Repr(PyObject* self) {
  const std::string text = "TensorGroup('" + Text(NameOf(self)) + "', " +
                           (AsGroup(self)->present ? SlotList(self) : std::string("absent")) + ")";
  return PyUnicode_FromString(text.c_str());
}

PyObject* GetName(PyObject* self, void*) { return Py_NewRef(NameOf(self)); }
PyObject* GetIsNone(PyObject* self, void*) { return PyBool_FromLong(!AsGroup(self)->present); }
PyObject* GetSlotNames(PyObject* self, void*) { return PySequence_List(SlotNamesOf(self)); }
PyObject* GetFramesPresent(PyObject* self, void*) { return Py_NewRef(AsGroup(self)->frames_present); }

PyGetSetDef kProperties[] = {
    {"name", GetName, nullptr, "The group type's name", nullptr},
    {"is_none", GetIsNone, nullptr, "True for an absent optional group (reading a slot then raises)", nullptr},
    {"slot_names", GetSlotNames, nullptr, "The slots' names, in order", nullptr},
    {"frames_present", GetFramesPresent, nullptr,
     "After compute_batch: bool[N], the frames in which the group was present; else None", nullptr},
    {nullptr, nullptr, nullptr, nullptr, nullptr},
};

PyObject* NoConstructor(PyTypeObject*, PyObject*, PyObject*) {
  PyErr_SetString(PyExc_TypeError, "TensorGroup objects are made by OutputCombiner calls");
  return nullptr;
}

PyType_Slot kSlots[] = {
    {Py_tp_dealloc, reinterpret_cast<void*>(Dealloc)},
    {Py_tp_repr, reinterpret_cast<void*>(Repr)},
    {Py_tp_getset, kProperties},
    {Py_tp_new, reinterpret_cast<void*>(NoConstructor)},
    {Py_mp_subscript, reinterpret_cast<void*>(GetItem)},
    {Py_mp_length, reinterpret_cast<void*>(Length)},
    {Py_sq_length, reinterpret_cast<void*>(Length)},
    {Py_sq_item, reinterpret_cast<void*>(ItemAt)},
    {Py_tp_iter, reinterpret_cast<void*>(Iterate)},
    {Py_tp_doc, const_cast<char*>("One group of values (upstream's TensorGroup): group[i] or group[\"slot\"] is a slot")},
    {0, nullptr},
};

PyType_Spec kSpec = {"teleopbench.TensorGroup", sizeof(TensorGroupObject), 0, Py_TPFLAGS_DEFAULT, kSlots};

}  // namespace

GroupNames::GroupNames(const std::string& name, const std::vector<std::string>& slot_names)
    : num_slots_(slot_names.size()) {
  py::tuple slots(slot_names.size());
  py::dict index;
  for (std::size_t i = 0; i < slot_names.size(); ++i) {
    slots[i] = py::str(slot_names[i]);
    index[slots[i]] = py::int_(i);
  }
  names_ = py::make_tuple(py::str(name), slots, index);
}

void AddTensorGroupType(py::module_& module, py::handle error) {
  PyObject* type = PyType_FromSpec(&kSpec);
  if (type == nullptr) throw py::error_already_set();
  group_type = reinterpret_cast<PyTypeObject*>(type);
  error_type = error.inc_ref().ptr();
  module.add_object("TensorGroup", py::handle(type));  // the module takes its own reference; group_type keeps ours
}

py::object MakeTensorGroup(const GroupNames& names, py::tuple values, bool present, py::object frames_present) {
  TensorGroupObject* group = PyObject_New(TensorGroupObject, group_type);
  if (group == nullptr) throw py::error_already_set();
  group->names = names.object().inc_ref().ptr();
  group->values = values.release().ptr();
  group->frames_present = frames_present.release().ptr();
  group->present = present;
  return py::reinterpret_steal<py::object>(reinterpret_cast<PyObject*>(group));
}

TensorGroupView ReadTensorGroup(py::handle value) {
  TensorGroupView view;
  if (group_type == nullptr || Py_TYPE(value.ptr()) != group_type) return view;
  TensorGroupObject* group = AsGroup(value.ptr());
  view.is_group = true;
  view.present = group->present;
  view.is_batch = group->frames_present != Py_None;
  view.name = Text(PyTuple_GET_ITEM(group->names, 0));
  view.values = py::reinterpret_borrow<py::tuple>(group->values);
  return view;
}

}  // namespace tb::python
