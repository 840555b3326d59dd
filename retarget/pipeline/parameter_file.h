#pragma once

// Parameter files: a node's live-tunable parameters (retarget::ParameterState) saved as a JSON object
// {name: value} and loaded back. File I/O and JSON live here, beside the other file formats, so the engine core
// (retarget/graph) neither reads files nor links a JSON library.
//
// Deviations from upstream's ParameterState.save/load, on purpose: a missing or malformed file is an error naming
// it (upstream returns False); loaded values are validated, all-or-nothing (upstream loads them unchecked).

#include <filesystem>

#include "retarget/graph/parameter_state.h"

namespace tb::pipeline {

/// Writes the saveable parameters of `state` (their requested values) as an indented JSON object {name: value},
/// in registration order, atomically (a temporary file renamed into place), creating parent directories.
/// @throws std::exception naming the file on I/O failure.
void SaveParameterFile(const retarget::ParameterState& state, const std::filesystem::path& path);

/// Reads a JSON object {name: value} and requests its values, all-or-nothing: an unknown name or an invalid value
/// changes nothing and is an error naming the file and the parameter. Parameters the file does not name keep their
/// values. @throws std::exception if the file is missing, not a regular file, or malformed.
void LoadParameterFile(retarget::ParameterState& state, const std::filesystem::path& path);

}  // namespace tb::pipeline
