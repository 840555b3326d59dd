#pragma once

// TensorGroup, the Python type of one output group (upstream's TensorGroup in shape: `group[0]` or
// `group["action_flat"]` is a slot's value, `is_none` says an optional group is absent, `len(group)` counts slots).
//
// Written against CPython's API rather than bound through pybind11: a step makes one per output, and a pybind11
// instance costs several times more to make and free (a type lookup by name hash, and an insert into and an erase
// from pybind11's instance registry), which was a quarter of a whole SO-101 step from Python.

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

namespace tb::python {

/// What every group of one graph output shares, made once: its name and slot names as Python objects.
class GroupNames {
 public:
  GroupNames(const std::string& name, const std::vector<std::string>& slot_names);
  /// A tuple (name, slot names, {slot name: index}) that each group of this output references.
  const pybind11::object& object() const { return names_; }
  std::size_t num_slots() const { return num_slots_; }

 private:
  pybind11::object names_;
  std::size_t num_slots_;
};

/// Creates the TensorGroup type and adds it to `module`. Called once, from the module's init.
void AddTensorGroupType(pybind11::module_& module, pybind11::handle error_type);

/// A new TensorGroup: `values` has one item per slot (ignored when absent); `frames_present` is a batch's bool[N]
/// mask, or None for one frame.
pybind11::object MakeTensorGroup(const GroupNames& names, pybind11::tuple values, bool present,
                                 pybind11::object frames_present);

/// The parts of a TensorGroup, for writing one back into a graph input; nullopt-like (values empty) if `value` is
/// not a TensorGroup.
struct TensorGroupView {
  bool is_group = false;
  bool present = false;
  bool is_batch = false;
  std::string name;
  pybind11::tuple values;
};
TensorGroupView ReadTensorGroup(pybind11::handle value);

}  // namespace tb::python
