// The SO-101 leader's full-arm read rate against the emulated bus at 1 Mbaud with wire-time modelling, compared
// with the wire-time limit: one SYNC READ request (14 bytes) plus six 8-byte replies at 10 bits per byte, plus
// six return delays -- 620 us, 1613 Hz, with LeRobot's return delay of 0. Counters: rate_hz (achieved), limit_hz,
// ratio (rate / limit; the README quotes it next to IsaacTeleop's 90 Hz and LeRobot's 60 Hz), allocs_per_iter.

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/so101_leader.h"
#include "tests/bench/bench_support.h"

namespace tb::feetech {
namespace {

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Arg: the servos' return delay in microseconds.
void BM_So101FullArmRead(benchmark::State& state) {
  const int return_delay_us = static_cast<int>(state.range(0));
  const std::string link =
      (std::filesystem::temp_directory_path() / ("tb_feetech_bench_" + std::to_string(::getpid()))).string();
  EmulatedBusConfig bus_config;
  bus_config.link_path = link;
  bus_config.baud_rate = 1'000'000;
  bus_config.model_wire_time = true;
  bus_config.return_delay_us = return_delay_us;
  EmulatedBus emulator(bus_config);
  emulator.Start();

  So101LeaderConfig config;
  config.port = link;
  config.timing.return_delay_us = return_delay_us;
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  for (int k = 0; k < 50; ++k) leader.Read(NowNs(), frame);  // warm-up: frame storage, page faults

  std::int64_t ok = 0;
  const auto start = std::chrono::steady_clock::now();
  {
    tb::testing::AllocationCounter allocations(state);
    for (auto _ : state) {
      if (leader.Read(NowNs(), frame) == devices::ReadStatus::kOk) ++ok;
      benchmark::DoNotOptimize(frame.joints.data());
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double rate = static_cast<double>(state.iterations()) / seconds;
  state.counters["rate_hz"] = rate;
  state.counters["limit_hz"] = leader.bus_limit_hz();
  state.counters["ratio"] = rate / leader.bus_limit_hz();
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
  leader.Close();
  emulator.Stop();
}
BENCHMARK(BM_So101FullArmRead)->Arg(0)->Arg(500)->UseRealTime()->MinTime(1.0)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace tb::feetech
