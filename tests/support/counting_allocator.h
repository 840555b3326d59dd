#pragma once

// Counts heap allocations made through operator new. Linking tests/support/counting_allocator.cc into an
// executable replaces the global operator new and delete (malloc and free underneath), so tests and benchmarks can
// prove that a per-frame path does not allocate.

namespace tb::testing {

/// Allocations made through operator new since the program started (all threads).
long AllocationCount();

/// The number of allocations `body` makes.
template <typename Body>
long CountAllocations(Body&& body) {
  const long before = AllocationCount();
  body();
  return AllocationCount() - before;
}

}  // namespace tb::testing
