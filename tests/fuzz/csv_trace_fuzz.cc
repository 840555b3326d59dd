// libFuzzer target for the CSV joint-trace reader (devices/replay/csv_trace.h): any byte string, parsed as a CSV
// trace (ParseCsvTrace, which LoadCsvTrace calls on the file's contents) with the default options and with the
// recordings/ gripper scale. It must either return a trace or throw a std::exception -- never crash, read out of
// bounds or loop -- and a trace it returns must keep the format's promises: at least one frame, every frame with the
// header's joints in order, finite positions, sample times that strictly increase.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "devices/replay/csv_trace.h"

namespace {

void Check(const tb::JointTrace& trace) {
  if (trace.frames.empty()) std::abort();
  const tb::JointStateFrame& first = trace.frames.front();
  if (first.joints.empty()) std::abort();
  for (std::size_t f = 0; f < trace.frames.size(); ++f) {
    const tb::JointStateFrame& frame = trace.frames[f];
    if (frame.joints.size() != first.joints.size()) std::abort();
    if (frame.sample_time_ns < 0 || frame.arrival_time_ns != frame.sample_time_ns) std::abort();
    if (f > 0 && frame.sample_time_ns <= trace.frames[f - 1].sample_time_ns) std::abort();
    for (std::size_t j = 0; j < frame.joints.size(); ++j) {
      if (frame.joints[j].name != first.joints[j].name || frame.joints[j].name.empty()) std::abort();
      if (!std::isfinite(frame.joints[j].position) || !frame.joints[j].valid) std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  tb::devices::CsvTraceOptions recordings;
  recordings.gripper_scale = 0.01;  // csv_trace.h: a gripper column in another unit than radians
  for (const tb::devices::CsvTraceOptions& options : {tb::devices::CsvTraceOptions{}, recordings}) {
    try {
      Check(tb::devices::ParseCsvTrace(text, "fuzz.csv", options));
    } catch (const std::exception&) {
      // Rejected trace: the expected outcome for most fuzz inputs.
    }
  }
  return 0;
}
