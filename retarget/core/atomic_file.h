#pragma once

// Writing files so that nothing is ever half-written: the contents go to a temporary file in the target's directory,
// which is renamed over the target only once it is complete (rename is atomic within one file system). A reader,
// or a crash, sees either the old file or the new one.

#include <filesystem>
#include <string_view>

namespace tb {

/// Writes `contents` to `path` atomically, creating parent directories. `caller` starts the error message.
/// @throws std::exception naming the file if it cannot be written or renamed into place (the temporary is removed).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents, std::string_view caller);

/// For writers that stream: a temporary path beside `path` (same directory, unique to this process and call), to be
/// committed with CommitTemporaryFile or removed.
std::filesystem::path TemporaryPathFor(const std::filesystem::path& path);

/// Renames `temporary` onto `path`; on failure removes `temporary` and throws naming both.
void CommitTemporaryFile(const std::filesystem::path& temporary, const std::filesystem::path& path,
                         std::string_view caller);

}  // namespace tb
