#pragma once

// Counts heap allocations, so tests and benchmarks can prove that a per-frame path does not allocate.
//
// Link the `tb_allocation_counter` target (tests/CMakeLists.txt). It replaces the global operator new and wraps
// malloc (-Wl,--wrap=malloc), because there are two ways to the heap: std containers go through operator new, while
// Eigen allocates dynamic matrices with std::malloc directly. The wrap covers every malloc call in the statically
// linked objects -- our libraries, where Eigen's allocation code is inlined.

namespace tb::testing {

/// Allocations through operator new or malloc since the program started (all threads).
long AllocationCount();

/// The number of allocations `body` makes.
template <typename Body>
long CountAllocations(Body&& body) {
  const long before = AllocationCount();
  body();
  return AllocationCount() - before;
}

}  // namespace tb::testing
