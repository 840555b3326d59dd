#pragma once

// teleopbench's bundled files -- scenes/, recordings/, scenarios/ -- and the names that refer to them, so that a
// command works from any folder: in a source checkout, from a build tree and after `cmake --install`.
//
// The data folder is, in this order: $TELEOPBENCH_DATA_DIR; <the binary's folder>/<bin-to-data> (the install's
// share/teleopbench); the source tree the binary was built from (a build-tree binary). A path a user gives is used
// as given when it exists; a relative one that does not is looked up in the data folder, so `scenes/so101_follower.xml`
// works outside the repository too.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace tb::cli {

/// The environment variable that overrides the data folder.
inline constexpr const char* kDataDirVariable = "TELEOPBENCH_DATA_DIR";

/// The data folder (see above). @throws std::exception naming the places searched when none holds the bundled files.
std::filesystem::path DataDir();

/// What a name given to a flag refers to.
enum class DataKind {
  kScene,     ///< scenes/NAME.xml
  kPipeline,  ///< scenes/pipelines/NAME.yaml
  kScenario,  ///< scenarios/NAME.yaml
};

/// `text` resolved: a built-in name (no '/' and no extension, e.g. "so101_follower") is the bundled file of that kind;
/// an existing path is kept; a relative path that does not exist is the data folder's file of that name when there
/// is one; otherwise `text` as given, for the reader to report. `base` (non-empty): relative paths are relative to
/// it first (a scenario file's folder).
std::string ResolveDataPath(std::string_view text, DataKind kind, const std::filesystem::path& base = {});

/// A stream spec (stream_spec.h) with its file part resolved as ResolveDataPath does (recordings/... is found in the
/// data folder); a device or synthetic spec is returned as it is. @throws UsageError starting with `flag` for a
/// malformed spec.
std::string ResolveStreamPath(const std::string& spec, std::string_view flag, const std::filesystem::path& base = {});

/// Whether `text` is a built-in name rather than a path.
bool IsBuiltinName(std::string_view text);

}  // namespace tb::cli
