#include "devices/mcap/mcap_format.h"

#include <string>

#include "retarget/core/error.h"

#if TB_MCAP_WITH_ZSTD
#include <zstd.h>
#endif
#if TB_MCAP_WITH_LZ4
#include <lz4frame.h>
#endif

namespace tb::mcap {
namespace {

// A recording chunk is at most a few MiB; anything claiming more is a corrupt or hostile size field, and
// refusing it keeps a fuzzed file from asking for gigabytes.
constexpr std::uint64_t kMaxUncompressedChunk = std::uint64_t{1} << 28;

}  // namespace

std::string_view OpcodeName(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: return "Header";
    case Opcode::kFooter: return "Footer";
    case Opcode::kSchema: return "Schema";
    case Opcode::kChannel: return "Channel";
    case Opcode::kMessage: return "Message";
    case Opcode::kChunk: return "Chunk";
    case Opcode::kMessageIndex: return "MessageIndex";
    case Opcode::kChunkIndex: return "ChunkIndex";
    case Opcode::kAttachment: return "Attachment";
    case Opcode::kAttachmentIndex: return "AttachmentIndex";
    case Opcode::kStatistics: return "Statistics";
    case Opcode::kMetadata: return "Metadata";
    case Opcode::kMetadataIndex: return "MetadataIndex";
    case Opcode::kSummaryOffset: return "SummaryOffset";
    case Opcode::kDataEnd: return "DataEnd";
  }
  return "unknown";
}

std::string_view CompressionName(Compression compression) {
  switch (compression) {
    case Compression::kNone: return "none";
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
  }
  return "none";
}

Compression ParseCompression(std::string_view name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  TB_THROW("ParseCompression(): unknown compression '", name, "'; valid: [none, zstd, lz4]");
}

std::optional<Compression> CompressionFromWire(std::string_view wire) {
  if (wire.empty()) return Compression::kNone;
  if (wire == "zstd") return Compression::kZstd;
  if (wire == "lz4") return Compression::kLz4;
  return std::nullopt;
}

bool CompressionAvailable(Compression compression) {
  switch (compression) {
    case Compression::kNone: return true;
    case Compression::kZstd: return TB_MCAP_WITH_ZSTD != 0;
    case Compression::kLz4: return TB_MCAP_WITH_LZ4 != 0;
  }
  return false;
}

void Compress(Compression compression, std::span<const std::uint8_t> input, std::vector<std::uint8_t>& output) {
  TB_THROW_UNLESS(CompressionAvailable(compression), "Compress(): this build has no ", CompressionName(compression),
                  " support (install libzstd-dev / liblz4-dev and reconfigure)");
  switch (compression) {
    case Compression::kNone:
      output.assign(input.begin(), input.end());
      return;
    case Compression::kZstd: {
#if TB_MCAP_WITH_ZSTD
      output.resize(ZSTD_compressBound(input.size()));
      const std::size_t size = ZSTD_compress(output.data(), output.size(), input.data(), input.size(), 3);
      TB_THROW_UNLESS(!ZSTD_isError(size), "Compress(): zstd: ", ZSTD_getErrorName(size));
      output.resize(size);
#endif
      return;
    }
    case Compression::kLz4: {
#if TB_MCAP_WITH_LZ4
      LZ4F_preferences_t preferences{};
      preferences.frameInfo.contentSize = input.size();
      output.resize(LZ4F_compressFrameBound(input.size(), &preferences));
      const std::size_t size =
          LZ4F_compressFrame(output.data(), output.size(), input.data(), input.size(), &preferences);
      TB_THROW_UNLESS(!LZ4F_isError(size), "Compress(): lz4: ", LZ4F_getErrorName(size));
      output.resize(size);
#endif
      return;
    }
  }
}

void Decompress(Compression compression, std::span<const std::uint8_t> input, std::uint64_t uncompressed_size,
                std::vector<std::uint8_t>& output) {
  TB_THROW_UNLESS(CompressionAvailable(compression), "this build cannot decompress ", CompressionName(compression),
                  " chunks (install libzstd-dev / liblz4-dev and reconfigure)");
  TB_THROW_UNLESS(uncompressed_size <= kMaxUncompressedChunk, "uncompressed size ", uncompressed_size,
                  " is implausibly large");
  if (compression == Compression::kNone) {
    TB_THROW_UNLESS(input.size() == uncompressed_size, "uncompressed chunk holds ", input.size(),
                    " bytes but declares ", uncompressed_size);
    output.assign(input.begin(), input.end());
    return;
  }
  output.resize(static_cast<std::size_t>(uncompressed_size));
  if (compression == Compression::kZstd) {
#if TB_MCAP_WITH_ZSTD
    const std::size_t size = ZSTD_decompress(output.data(), output.size(), input.data(), input.size());
    TB_THROW_UNLESS(!ZSTD_isError(size), "zstd: ", ZSTD_getErrorName(size));
    TB_THROW_UNLESS(size == uncompressed_size, "zstd chunk decompressed to ", size, " bytes, declared ",
                    uncompressed_size);
#endif
    return;
  }
#if TB_MCAP_WITH_LZ4
  LZ4F_dctx* context = nullptr;
  TB_THROW_UNLESS(!LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION)),
                  "lz4: cannot create a decompression context");
  std::size_t produced = 0;
  std::size_t consumed = 0;
  std::size_t status = 1;
  std::string problem;
  // LZ4F_decompress may stop early (e.g. between blocks); loop until the frame ends or nothing moves.
  while (status != 0) {
    std::size_t out_size = output.size() - produced;
    std::size_t in_size = input.size() - consumed;
    status = LZ4F_decompress(context, output.data() + produced, &out_size, input.data() + consumed, &in_size,
                             nullptr);
    if (LZ4F_isError(status)) {
      problem = std::string("lz4: ") + LZ4F_getErrorName(status);
      break;
    }
    produced += out_size;
    consumed += in_size;
    if (status != 0 && out_size == 0 && in_size == 0) {
      problem = "lz4: truncated frame";
      break;
    }
  }
  LZ4F_freeDecompressionContext(context);
  TB_THROW_UNLESS(problem.empty(), problem);
  TB_THROW_UNLESS(produced == uncompressed_size, "lz4 chunk decompressed to ", produced, " bytes, declared ",
                  uncompressed_size);
#endif
}

}  // namespace tb::mcap
