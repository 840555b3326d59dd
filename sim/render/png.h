#pragma once

// PNG files of rendered frames (stb_image_write, Debian's libstb), written atomically.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>

namespace tb::sim {

/// Writes an 8-bit RGB image (rows top-down, width x height x 3 bytes) as PNG, through a temporary file renamed
/// into place. `caller` starts error messages. @throws std::exception naming the file if it cannot be written.
void WritePng(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> rgb,
              std::string_view caller);

}  // namespace tb::sim
