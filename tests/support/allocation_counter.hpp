#pragma once
/// Counts heap allocations made through operator new in this test executable, to prove that the
/// kinematics and solver loops allocate nothing. Include it in exactly one source of a test.

#include <atomic>
#include <cstdlib>
#include <new>

namespace stance::testing {
inline std::atomic<long> g_allocations{0};
/// Number of operator new calls so far.
inline long allocation_count() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace stance::testing

__attribute__((noinline)) void* operator new(std::size_t size) {
  stance::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// Out of line, so the compiler does not pair an inlined free() with a new-expression.
__attribute__((noinline)) void operator delete(void* p) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::size_t) noexcept { std::free(p); }
