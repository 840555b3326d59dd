#pragma once

// Moving one frame's values across the language boundary: Python values into a graph's leaf-input buffers, and a
// graph's output buffers out as TensorGroup objects (upstream's output shape: a group indexed by slot).
//
// This is the per-frame path of a Python step, so it is written against CPython's API where that saves time: keys
// are looked up with interned strings made once, exact floats are read without a conversion call, and a message's
// text is only put together when a value is refused.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "python/tensor_group.h"
#include "retarget/graph/group_buffer.h"
#include "retarget/graph/tensor_types.h"

namespace tb::python {

/// Where a value sits, for messages: `<input> slot '<slot>' joints[<joint>] key '<key>'`, each part when set.
/// Formatted only when a value is refused, so the per-frame path builds no string.
struct ValuePath {
  const std::string* input = nullptr;  ///< e.g. "leaf 'leader' input 'deviceio_joint_state'"
  const std::string* slot = nullptr;
  std::ptrdiff_t joint = -1;
  const char* key = nullptr;

  ValuePath Slot(const std::string& name) const { return {input, &name, joint, key}; }
  ValuePath Joint(std::ptrdiff_t index) const { return {input, slot, index, nullptr}; }
  ValuePath Key(const char* name) const { return {input, slot, joint, name}; }
  std::string Text() const;
};

/// `text` as an interned Python str: a key made once whose lookups in dicts of literal keys compare by identity.
pybind11::str InternedStr(const std::string& text);

/// dict[key] as a borrowed pointer, nullptr when absent (`key` best made once with InternedStr).
PyObject* DictItem(PyObject* dict, const pybind11::str& key);

/// `value` as a C-contiguous, native-order numpy array of `dtype` and `shape`: a numpy array must have both (its
/// byte order and layout are fixed up when they differ), a list or tuple is converted.
/// @throws tb::Error `<at>: expected float32[4,4], got a float64[4,4] array` and the like
pybind11::array CheckedArray(pybind11::handle value, retarget::DType dtype, const std::vector<std::int64_t>& shape,
                             const ValuePath& at);

/// Writes `value` into `buffer` (a leaf input of type `type`): None leaves it absent; a dict maps slot names to
/// values (every slot, no other); a list or tuple gives the slots in order; a TensorGroup is copied; for a one-slot
/// group the value itself may stand for the slot. A joint-state slot takes upstream's record as a dict:
/// {"device_id": str, "joints": [{"name": str, "position": float, "velocity"?, "effort"?, "valid"?: bool}],
/// "sample_time_ns"?: int (default `default_time_ns`)}. Arrays must have the slot's shape, and its dtype when they
/// are numpy arrays (a float64 array in a float32 slot is refused, as upstream refuses it).
/// @throws tb::Error `<where> slot '<slot>': expected ..., got ...` for a value that does not fit.
/// `slot_keys` are the slots' names as Python keys (SlotKeys(type), made once).
void WriteGroup(retarget::GroupBuffer& buffer, const retarget::GroupType& type,
                const std::vector<pybind11::str>& slot_keys, pybind11::handle value, const std::string& where,
                std::int64_t default_time_ns);

/// The slot names of `type` as interned Python keys, for WriteGroup.
std::vector<pybind11::str> SlotKeys(const retarget::GroupType& type);

/// How one graph output leaves the engine: its name as a Python key, its names, and per array slot the numpy
/// dtype and shape, made when the OutputCombiner is built.
class OutputReader {
 public:
  /// `owner` keeps `buffer` alive: every view handed out holds a reference to it.
  OutputReader(const std::string& name, const retarget::GroupBuffer& buffer, pybind11::object owner);

  /// The group as it is now: arrays copied (new numpy arrays every call, as upstream's retargeters make), or, with
  /// `copy` false, read-only views of the engine's buffers that the next compute overwrites.
  pybind11::object Read(bool copy) const;

  const pybind11::str& key() const { return key_; }
  const retarget::GroupBuffer& buffer() const { return *buffer_; }
  const GroupNames& names() const { return names_; }

 private:
  struct SlotReader {
    pybind11::dtype dtype;                // arrays only
    std::vector<pybind11::ssize_t> shape;  // arrays only
    pybind11::object view;                // arrays only: the read-only view of the buffer
  };

  pybind11::str key_;
  const retarget::GroupBuffer* buffer_;
  GroupNames names_;
  std::vector<SlotReader> slots_;
};

/// Python's value of scalar slot `index` of `buffer` (a float, int or bool), or a copy of a joint-state record.
pybind11::object ScalarValue(const retarget::GroupBuffer& buffer, std::size_t index);

/// The numpy dtype of `dtype` (float32, ..., uint8).
pybind11::dtype NumpyDType(retarget::DType dtype);

/// A Python value's type name, for messages ("float", "ndarray", ...).
std::string TypeName(pybind11::handle value);

}  // namespace tb::python
