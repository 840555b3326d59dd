#include "sim/render/png.h"

#include <stb_image_write.h>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"

namespace tb::sim {

void WritePng(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> rgb,
              std::string_view caller) {
  TB_DEMAND(width > 0 && height > 0 &&
            rgb.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  PendingFile file(path, caller);
  TB_THROW_UNLESS(stbi_write_png(file.temporary().c_str(), width, height, /*comp=*/3, rgb.data(),
                                 /*stride_in_bytes=*/width * 3) != 0,
                  caller, ": cannot write the PNG '", path.string(), "'");
  file.Commit();
}

}  // namespace tb::sim
