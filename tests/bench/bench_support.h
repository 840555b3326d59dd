#pragma once

// Shared pieces of teleopbench_bench.

#include <benchmark/benchmark.h>

#include "tests/support/counting_allocator.h"

namespace tb::testing {

/// Reports the allocations of the timed loop as the counter `allocs_per_iter` (operator new and malloc).
class AllocationCounter {
 public:
  explicit AllocationCounter(benchmark::State& state) : state_(state), start_(AllocationCount()) {}
  ~AllocationCounter() {
    state_.counters["allocs_per_iter"] =
        benchmark::Counter(static_cast<double>(AllocationCount() - start_), benchmark::Counter::kAvgIterations);
  }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

 private:
  benchmark::State& state_;
  long start_;
};

}  // namespace tb::testing
