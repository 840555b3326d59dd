#include "retarget/core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <fstream>
#include <string>
#include <system_error>

#include "retarget/core/error.h"

namespace tb {

std::filesystem::path TemporaryPathFor(const std::filesystem::path& path) {
  // Unique per process and per call, so that concurrent writers (threads or processes) never share a temporary.
  static std::atomic<std::uint64_t> counter{0};
  return path.parent_path() / ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                               std::to_string(counter.fetch_add(1, std::memory_order_relaxed)));
}

void CommitTemporaryFile(const std::filesystem::path& temporary, const std::filesystem::path& path,
                         std::string_view caller) {
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    TB_THROW(caller, ": cannot rename '", temporary.string(), "' to '", path.string(), "': ", error.message());
  }
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents, std::string_view caller) {
  const std::filesystem::path parent = path.parent_path();
  if (!parent.empty()) {
    std::error_code error;
    std::filesystem::create_directories(parent, error);
    TB_THROW_UNLESS(!error, caller, ": cannot create the directory '", parent.string(), "': ", error.message());
  }
  const std::filesystem::path temporary = TemporaryPathFor(path);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    TB_THROW_UNLESS(out.is_open(), caller, ": cannot create '", temporary.string(), "'");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (out.fail()) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      TB_THROW(caller, ": cannot write '", temporary.string(), "'");
    }
  }
  CommitTemporaryFile(temporary, path, caller);
}

}  // namespace tb
