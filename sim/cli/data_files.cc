#include "sim/cli/data_files.h"

#include <unistd.h>

#include <array>
#include <cstdlib>
#include <optional>
#include <system_error>
#include <vector>

#include "retarget/core/error.h"
#include "sim/cli/stream_spec.h"

namespace tb::cli {
namespace {

namespace fs = std::filesystem;

// A file every data folder holds: how a candidate is recognised.
constexpr std::string_view kMarkerFile = "scenes/so101_follower.xml";

bool Exists(const fs::path& path) {
  std::error_code error;
  return fs::exists(path, error);
}

fs::path ExecutableFolder() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::path() : self.parent_path();
}

// The data folder, or none; `searched` gets the places looked at. An explicit $TELEOPBENCH_DATA_DIR that is wrong
// is an error, not a reason to look elsewhere.
std::optional<fs::path> FindDataDir(std::vector<fs::path>& searched) {
  if (const char* variable = std::getenv(kDataDirVariable); variable != nullptr && *variable != '\0') {
    const fs::path dir(variable);
    TB_THROW_UNLESS(Exists(dir / kMarkerFile), "$", kDataDirVariable, " = '", dir.string(),
                    "' holds no teleopbench data (no ", kMarkerFile, ")");
    return dir;
  }
  if (const fs::path bin = ExecutableFolder(); !bin.empty()) {
    searched.push_back((bin / TB_DATA_DIR_FROM_BIN).lexically_normal());
    if (Exists(searched.back() / kMarkerFile)) return searched.back();
  }
  searched.emplace_back(TB_BUILD_DATA_DIR);
  if (Exists(searched.back() / kMarkerFile)) return searched.back();
  return std::nullopt;
}

}  // namespace

fs::path DataDir() {
  std::vector<fs::path> searched;
  if (std::optional<fs::path> dir = FindDataDir(searched)) return *dir;
  std::string places;
  for (const fs::path& place : searched) places += (places.empty() ? "" : ", ") + place.string();
  TB_THROW("cannot find teleopbench's data (scenes, recordings, scenarios): searched ", places, "; set $",
           kDataDirVariable, " to the folder that holds ", kMarkerFile);
}

bool IsBuiltinName(std::string_view text) {
  return !text.empty() && text.find('/') == std::string_view::npos && text.find('.') == std::string_view::npos;
}

std::string ResolveDataPath(std::string_view text, DataKind kind, const fs::path& base) {
  if (IsBuiltinName(text)) {
    constexpr std::array<std::pair<std::string_view, std::string_view>, 3> kLayout = {
        {{"scenes/", ".xml"}, {"scenes/pipelines/", ".yaml"}, {"scenarios/", ".yaml"}}};
    const auto& [folder, extension] = kLayout[static_cast<std::size_t>(kind)];
    return (DataDir() / folder / (std::string(text) + std::string(extension))).string();
  }
  const fs::path path(text);
  if (path.is_absolute()) return std::string(text);
  if (!base.empty() && Exists(base / path)) return (base / path).string();
  if (Exists(path)) return std::string(text);
  // Not here: the bundled file of that relative name, if the data folder can be found and has it (if not, the
  // reader reports the path as given).
  std::vector<fs::path> searched;
  if (const std::optional<fs::path> dir = FindDataDir(searched); dir && Exists(*dir / path)) {
    return (*dir / path).string();
  }
  return base.empty() ? std::string(text) : (base / path).string();
}

std::string ResolveStreamPath(const std::string& text, std::string_view flag, const fs::path& base) {
  const StreamSpec spec = ParseStreamSpec(text, flag);
  const bool names_a_file = spec.is_file() || (spec.kind == StreamKind::kEmulated && !spec.path.empty());
  if (!names_a_file) return text;
  const std::size_t at = text.find(spec.path);
  // The kind only matters for built-in names, which a file spec never is (it has an extension).
  const std::string resolved = ResolveDataPath(spec.path, DataKind::kScenario, base);
  return at == std::string::npos ? text : text.substr(0, at) + resolved + text.substr(at + spec.path.size());
}

}  // namespace tb::cli
