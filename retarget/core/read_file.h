#pragma once

// Reading a whole input file, the same way for every reader: only a regular file, and only up to a size limit, so
// that no input (a folder, /dev/zero, a FIFO that never ends, a huge file) can make a reader hang or exhaust
// memory. Errors name the file, what it was read as, and what was wrong, in one line.
//
//   const std::string text = tb::ReadRegularFile(path, tb::kMaxConfigFileBytes, "LoadPipelineFile()", "pipeline");

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tb {

/// Limit for configuration files (pipelines, URDFs, calibrations, parameter files): the largest real one is a few
/// hundred KB.
inline constexpr std::uintmax_t kMaxConfigFileBytes = std::uintmax_t{64} << 20;  // 64 MiB
/// Limit for recorded traces (CSV, MCAP), which are read into memory whole.
inline constexpr std::uintmax_t kMaxTraceFileBytes = std::uintmax_t{4} << 30;  // 4 GiB

/// Checks that `path` is a regular file of at most `max_bytes`; returns its size.
/// @throws std::exception "<caller>: cannot read <what> '<path>': <reason>" otherwise.
std::uintmax_t CheckRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view caller,
                                std::string_view what);

/// The whole contents of a regular file of at most `max_bytes` (CheckRegularFile first).
std::string ReadRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view caller,
                            std::string_view what);

/// The same, as bytes.
std::vector<std::uint8_t> ReadRegularFileBytes(const std::filesystem::path& path, std::uintmax_t max_bytes,
                                               std::string_view caller, std::string_view what);

}  // namespace tb
