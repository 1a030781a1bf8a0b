// "No allocation per contact in the hot loop" (docs/DEM.md §5), checked by counting
// every operator new of this test binary while a settling packing and a rotor scene step on:
// a step without a list rebuild allocates nothing at all, and a rebuild allocates a bounded
// number of times that does not grow with the contacts (buffers keep their capacity).
#include <atomic>
#include <cstdlib>
#include <new>
#include <utility>

#include "dem_test_support.hpp"

#include "bench/support/standard_scene.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

namespace {
void* counted_malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
}  // namespace

// Replaceable global allocation functions (counting only while g_counting is set).
void* operator new(std::size_t n) {
  if (void* p = counted_malloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
// the nothrow forms too (std::stable_sort's buffer): every form this binary uses is replaced, so
// memory never crosses between these and a sanitizer's own (ASan: alloc-dealloc mismatch)
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_malloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace thixodem::dem;
using namespace thixodem::bench;

namespace {
struct AllocationCount {
  long in_plain_steps = 0;       // allocations in steps without a list rebuild
  long in_rebuild_steps = 0;     // allocations in steps with one
  std::uint64_t plain_steps = 0, rebuild_steps = 0;
  std::uint64_t contacts = 0;    // particle–particle contacts at the end
};

AllocationCount count_allocations(bool rotor, int threads) {
  StandardScene s;
  s.particles = 400;
  s.rotor = rotor;
  WorldConfig config = standard_config(s, threads);
  // the cost balance: a measured one repartitions when the timings say so, and a repartition
  // may grow a ghost list (as a rebuild may grow a list row)
  config.balance = RangeBalance::cost;
  World w(config, s.contact, s.contact);
  populate_standard_world(w, s);
  w.initialize();
  w.advance(2500);  // the fall: lists grow to their working size
  AllocationCount c;
  for (int k = 0; k < 300; ++k) {
    const std::uint64_t rebuilds = w.rebuild_count();
    g_allocations = 0;
    g_counting = true;
    w.step();
    g_counting = false;
    if (w.rebuild_count() == rebuilds) {
      c.in_plain_steps += g_allocations;
      ++c.plain_steps;
    } else {
      c.in_rebuild_steps += g_allocations;
      ++c.rebuild_steps;
    }
  }
  c.contacts = w.contact_stats().particle_particle;
  return c;
}
}  // namespace

TEST_CASE("hot loop: a step without a rebuild allocates nothing (settling bed on 1 and 2 threads and rotor)") {
  for (const auto& [rotor, threads] : {std::pair{false, 1}, std::pair{false, 2}, std::pair{true, 1}}) {
      INFO("rotor " << rotor << ", threads " << threads);
      const AllocationCount c = count_allocations(rotor, threads);
      REQUIRE(c.plain_steps > 100);
      CHECK(c.in_plain_steps == 0);
      REQUIRE(c.contacts > 100);
      // a rebuild may allocate (a list row longer than before), but a bounded number of times,
      // far below one per contact
      if (c.rebuild_steps > 0)
        CHECK(static_cast<double>(c.in_rebuild_steps) / static_cast<double>(c.rebuild_steps) <
              0.1 * static_cast<double>(c.contacts));
    }
}
