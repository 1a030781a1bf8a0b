#pragma once
// Chunks of the threads' particle ranges, handed out owner first, then stolen.
//
// A sweep that must both stay on the core that owns the data and not wait for the slower
// core uses this: range r (contiguous particles, the contact pass's range of thread r) is cut
// into chunks, large at its front and small at its back; thread r takes its own range's chunks
// from the front; a thread whose range is done takes the chunks left in another range from its
// back. Almost every particle is then handled by the core that integrates it and computes its
// contacts (a line written by the other core is slow to read: docs/DEM.md §5), and neither core
// idles while chunks are left (equal static ranges
// left the faster core waiting; dynamic chunks over the whole index range moved half of every
// list to the other core's cache).
//
// Which thread takes a chunk depends on timing; what a chunk contains does not, so a sweep
// whose chunks write disjoint outputs gives the same result on any thread count.
//
//   RangeChunks chunks;
//   chunks.reset(bounds, n, nt);         // serial: bounds b_0 = 0 <= … <= b_nt = n
//   #pragma omp parallel num_threads(nt)
//   { std::size_t c; while (chunks.next(omp_get_thread_num(), c)) work(chunks.begin(c), chunks.end(c)); }
//   chunks.rearm();                      // serial: every chunk back for the next sweep
//
// next() is lock-free: one 64-bit word per range holds its front and back chunk, each on its
// own cache line.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <omp.h>
#include <span>
#include <vector>

namespace thixodem::dem {

// Whether `bounds` are `ranges` ranges of [0, n): b_0 = 0 <= b_1 <= … <= b_ranges = n.
inline bool ranges_fit(std::span<const std::uint32_t> bounds, std::size_t n, std::size_t ranges) {
  return bounds.size() == ranges + 1 && bounds.front() == 0 && bounds.back() == n &&
         std::is_sorted(bounds.begin(), bounds.end());
}

// Edge r (0 … ranges) of `ranges` ranges of [0, n): bounds[r] when the bounds fit, else that
// of equal ranges.
inline std::size_t range_edge(std::span<const std::uint32_t> bounds, bool fit, std::size_t n,
                              std::size_t ranges, std::size_t r) {
  return fit ? bounds[r] : n * r / ranges;
}

// f(b, e) for each of `threads` particle ranges of [0, n), range r on thread r: the ranges of
// `bounds` (b_0 = 0 <= … <= b_threads = n), or equal ones where bounds do not fit (none yet,
// or stale). A sweep over per-particle data then stays in the cache of the core that
// integrates those particles.
template <class F>
void for_each_range(std::span<const std::uint32_t> bounds, std::size_t n, int threads, F&& f) {
  const int nt = std::max(1, threads);
  const auto nr = static_cast<std::size_t>(nt);
  const bool given = ranges_fit(bounds, n, nr);
#pragma omp parallel num_threads(nt) if (nt > 1)
  for (int r = omp_get_thread_num(); r < nt; r += omp_get_num_threads()) {
    const auto k = static_cast<std::size_t>(r);
    f(range_edge(bounds, given, n, nr, k), range_edge(bounds, given, n, nr, k + 1));
  }
}

class RangeChunks {
 public:
  static constexpr std::size_t kMinChunk = 32;  // particles: far more work than a hand-out
  static constexpr std::size_t kShrink = 8;     // each chunk 1/kShrink of what is left

  // Ranges [bounds[r], bounds[r + 1]) of `n` particles; bounds that do not fit (ranges_fit:
  // empty, stale, unsorted): `ranges` equal ones. One range: one chunk (nothing to share).
  // Each chunk is 1/kShrink of what is left of its range (at least kMinChunk, but for the
  // range's tail): large chunks at the front for the owner, small ones at the back, where the
  // owner ends and the thieves begin, so that neither waits for the other longer than a small
  // chunk (about 8 ln(len / kMinChunk) chunks per range, whatever its length). Halving instead
  // left the thief idle behind the owner's first chunk whenever a range held more than twice
  // its share of the sweep's work (the list build's cost is not the contact pass's, which cut
  // the ranges: a falling cloud scans cells full of particles it does not touch); the gaps at
  // the end of the sweep: bench/RESULTS.md, "Figures behind the code's design".
  void reset(std::span<const std::uint32_t> bounds, std::size_t n, int ranges) {
    const auto nr = static_cast<std::size_t>(std::max(1, ranges));
    const bool given = ranges_fit(bounds, n, nr);
    start_.clear();
    range_chunk_.assign(nr + 1, 0);
    for (std::size_t r = 0; r < nr; ++r) {
      range_chunk_[r] = start_.size();
      std::size_t b = range_edge(bounds, given, n, nr, r);
      const std::size_t e = range_edge(bounds, given, n, nr, r + 1);
      if (nr == 1) {
        if (b < e) start_.push_back(b);
        continue;
      }
      while (b < e) {
        start_.push_back(b);
        const std::size_t rest = e - b;
        b += std::min(rest, std::max(kMinChunk, rest / kShrink));
      }
    }
    range_chunk_[nr] = start_.size();
    start_.push_back(n);
    if (words_.size() < nr) words_ = std::vector<Word>(nr);  // atomics: built anew, not resized
    rearm();
  }

  // Every chunk untaken again (the same cut).
  void rearm() {
    for (std::size_t r = 0; r + 1 < range_chunk_.size(); ++r)
      words_[r].v.store(pack(range_chunk_[r], range_chunk_[r + 1]), std::memory_order_relaxed);
  }

  std::size_t count() const { return start_.size() - 1; }  // chunks, in index order
  std::size_t begin(std::size_t c) const { return start_[c]; }
  std::size_t end(std::size_t c) const { return start_[c + 1]; }
  int ranges() const { return static_cast<int>(range_chunk_.size()) - 1; }
  // the first chunk of range r (r = ranges(): count())
  std::size_t first_chunk(int r) const { return range_chunk_[static_cast<std::size_t>(r)]; }

  // The next chunk for thread t: its own range's front, else the back of the next range
  // (in ring order) that has chunks left; false when every chunk is taken.
  bool next(int t, std::size_t& chunk) {
    const int nr = ranges();
    if (t < nr && take(static_cast<std::size_t>(t), true, chunk)) return true;
    for (int k = 1; k <= nr; ++k) {
      const int r = (t + k) % nr;
      if (take(static_cast<std::size_t>(r), false, chunk)) return true;
    }
    return false;
  }

 private:
  struct alignas(64) Word {
    std::atomic<std::uint64_t> v{0};
  };
  static std::uint64_t pack(std::size_t front, std::size_t back) {
    return (static_cast<std::uint64_t>(front) << 32) | static_cast<std::uint64_t>(back);
  }
  bool take(std::size_t r, bool front, std::size_t& chunk) {
    std::atomic<std::uint64_t>& w = words_[r].v;
    std::uint64_t cur = w.load(std::memory_order_relaxed);
    for (;;) {
      const std::size_t f = cur >> 32, b = cur & 0xffffffffu;
      if (f >= b) return false;
      const std::uint64_t want = front ? pack(f + 1, b) : pack(f, b - 1);
      if (w.compare_exchange_weak(cur, want, std::memory_order_relaxed)) {
        chunk = front ? f : b - 1;
        return true;
      }
    }
  }

  std::vector<std::size_t> start_;        // first particle of each chunk, then n
  std::vector<std::size_t> range_chunk_;  // first chunk of each range, then count()
  std::vector<Word> words_;               // one per range (at least)
};

}  // namespace thixodem::dem
