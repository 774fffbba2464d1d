// Counts heap allocations made by the calling thread, to prove that a real-time path allocates
// nothing (Drake's LimitMalloc habit). Linked into a test binary, alloc_counter.cpp replaces
// malloc/calloc/realloc/free and the global operator new/delete with counting forwarders to
// glibc, so allocations from C code (Bullet, KDL internals) are seen as well as C++ ones.
// Not for sanitizer builds: ASan brings its own allocator.
#pragma once

#include <cstddef>

namespace hil::test {

/// Counts this thread's allocations between construction and allocations() / destruction.
class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// malloc, calloc, realloc and operator new calls since construction.
  [[nodiscard]] std::size_t allocations() const noexcept;

 private:
  std::size_t start_;
  bool was_counting_;
};

/// True when the counting allocator is linked in and counts this thread's allocations (a guard
/// against a test that proves nothing).
[[nodiscard]] bool allocationCountingActive() noexcept;

}  // namespace hil::test
