// PopulationIntegrator::advance allocates nothing after its first call that integrates with
// CVODE (the coupled loop calls it thousands of times): every allocation of this test binary is counted while advance runs —
// C++ operator new, and malloc/calloc/realloc too (SUNDIALS is C), by replacing glibc's malloc
// family with counting forwarders to glibc's own (__libc_malloc, ...). Under a sanitizer, which
// replaces malloc itself, only operator new is counted.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "helpers.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define THIXODEM_COUNT_MALLOC 0
#elif defined(__GLIBC__)
#define THIXODEM_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
// glibc's replaceable malloc family (glibc manual, "Replacing malloc"): the four core functions;
// memalign and friends stay glibc's, which is the same allocator.
void* malloc(std::size_t n) noexcept {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) noexcept { __libc_free(p); }
}
#else
#define THIXODEM_COUNT_MALLOC 0
#endif

// Replaceable global allocation functions: counted, then glibc's malloc.
void* operator new(std::size_t n) {
#if !THIXODEM_COUNT_MALLOC
  count();
#endif
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
#if !THIXODEM_COUNT_MALLOC
  count();
#endif
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace thixodem::kinetics;

TEST_CASE("advance allocates nothing after its first CVODE call (CVODE, closed-form rest and shear)") {
  // The counter itself works: a vector allocates.
  g_allocations = 0;
  g_counting = true;
  { std::vector<double> v(10); (void)v; }
  g_counting = false;
  REQUIRE(g_allocations.load() >= 1);

  const Rates r = series_rates(1);
  for (const bool closed_form_shear : {false, true}) {
    PopulationOptions o;
    o.closed_form_shear = closed_form_shear;
    PopulationIntegrator integrator(r, o);
    PopulationState s = initial_population_state(r, 0.0);
    // The first call that integrates with CVODE may allocate: CVODE's linear solver creates its
    // saved Jacobian on its first step (cvLsInitialize). Nothing after that.
    s = integrator.advance(s, 1e-3, 10.0).state;
    g_allocations = 0;
    g_counting = true;
    long calls = 0;
    for (int i = 0; i < 200; ++i) {
      const double g = (i % 4 == 0) ? 0.0 : (i % 4 == 1 ? 10.0 : (i % 4 == 2 ? 1000.0 : 0.1));
      s = integrator.advance(s, i % 2 == 0 ? 1e-3 : 0.5, g).state;
      ++calls;
    }
    g_counting = false;
    INFO("closed_form_shear " << closed_form_shear << ", " << calls << " calls");
    CHECK(g_allocations.load() == 0);
    CHECK(s.t_s > 50.0);
  }
}
