#include "retarget/core/read_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include "retarget/core/error.h"

namespace tb {
namespace {

std::string DescribeLimit(std::uintmax_t bytes) {
  if (bytes >= (std::uintmax_t{1} << 30) && bytes % (std::uintmax_t{1} << 30) == 0) {
    return std::to_string(bytes >> 30) + " GiB";
  }
  if (bytes >= (std::uintmax_t{1} << 20) && bytes % (std::uintmax_t{1} << 20) == 0) {
    return std::to_string(bytes >> 20) + " MiB";
  }
  return std::to_string(bytes) + " bytes";
}

// Reads exactly `size` bytes into `out` (resized), and refuses a file that grew meanwhile past the limit.
template <typename Buffer>
void ReadInto(const std::filesystem::path& path, std::uintmax_t size, std::uintmax_t max_bytes,
              std::string_view caller, std::string_view what, Buffer& out) {
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (file == nullptr) TB_THROW(caller, ": cannot read ", what, " '", path.string(), "': ", std::strerror(errno));
  out.resize(static_cast<std::size_t>(size));
  std::size_t total = 0;
  while (total < out.size()) {
    const std::size_t count = std::fread(out.data() + total, 1, out.size() - total, file.get());
    if (count == 0) break;
    total += count;
  }
  if (std::ferror(file.get())) TB_THROW(caller, ": cannot read ", what, " '", path.string(), "': ", std::strerror(errno));
  out.resize(total);  // it shrank while we read: what is there is what we have
  TB_THROW_UNLESS(std::fgetc(file.get()) == EOF || total < max_bytes, caller, ": cannot read ", what, " '",
                  path.string(), "': it grew past the limit of ", DescribeLimit(max_bytes), " while being read");
}

}  // namespace

std::uintmax_t CheckRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view caller,
                                std::string_view what) {
  const auto fail = [&](const std::string& reason) {
    TB_THROW(caller, ": cannot read ", what, " '", path.string(), "': ", reason);
  };
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) fail(error && error != std::errc::no_such_file_or_directory ? error.message()
                                                                                                    : "no such file");
  if (std::filesystem::is_directory(status)) fail("it is a folder, not a file");
  if (!std::filesystem::is_regular_file(status)) fail("not a regular file (a device, FIFO or socket)");
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) fail(error.message());
  if (size > max_bytes) {
    fail(std::to_string(size) + " bytes is more than the limit for a " + std::string(what) + " (" +
         DescribeLimit(max_bytes) + ")");
  }
  return size;
}

std::string ReadRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view caller,
                            std::string_view what) {
  const std::uintmax_t size = CheckRegularFile(path, max_bytes, caller, what);
  std::string text;
  ReadInto(path, size, max_bytes, caller, what, text);
  return text;
}

std::vector<std::uint8_t> ReadRegularFileBytes(const std::filesystem::path& path, std::uintmax_t max_bytes,
                                               std::string_view caller, std::string_view what) {
  const std::uintmax_t size = CheckRegularFile(path, max_bytes, caller, what);
  std::vector<std::uint8_t> bytes;
  ReadInto(path, size, max_bytes, caller, what, bytes);
  return bytes;
}

}  // namespace tb
