// Rebuilding the contact lists: escape check, binning, the periodic renumbering in Morton order
// of the cells (cache locality: particles that are neighbours in space become neighbours in
// memory, so the gathers of the contact pass hit cache lines already loaded), the new lists with
// their history carried over; then the threads' ranges are cut again (dem/thread_ranges.hpp).
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <numeric>
#include <utility>
#include <vector>

#include "dem/range_chunks.hpp"
#include "dem/world.hpp"
#include "dem/message_format.hpp"

namespace thixodem::dem {
namespace {
// Interleaves the low 21 bits of x, y, z (Morton / Z-order code).
std::uint64_t spread3(std::uint32_t v) {
  std::uint64_t x = v & 0x1FFFFFU;
  x = (x | x << 32) & 0x1F00000000FFFFULL;
  x = (x | x << 16) & 0x1F0000FF0000FFULL;
  x = (x | x << 8) & 0x100F00F00F00F00FULL;
  x = (x | x << 4) & 0x10C30C30C30C30C3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
std::uint64_t morton3(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}

std::string g(double x) { return format_number(x); }

}  // namespace

void World::rebuild_lists(bool allow_reorder) {
  const std::size_t n = p_.size();
  const auto ni = static_cast<std::int64_t>(n);
  std::atomic<bool> any_escaped{false};
  for_each_range(ranges_.bounds(), n, threads_, [&](std::size_t b, std::size_t e) {
    bool out = false;
    for (std::size_t i = b; i < e; ++i) {
      const Vec3& x = p_.x[i];
      out = out || (x.array() < grid_.lo.array()).any() || (x.array() > grid_.hi.array()).any();
    }
    if (out) any_escaped.store(true, std::memory_order_relaxed);
  });
  const bool escaped = any_escaped.load(std::memory_order_relaxed);
  for (std::size_t i = 0; escaped && i < n; ++i) {
    const Vec3& x = p_.x[i];
    if ((x.array() < grid_.lo.array()).any() || (x.array() > grid_.hi.array()).any()) {
      // NaN positions fail every comparison and are caught by the finite check instead
      throw SimulationError("particle " + std::to_string(p_.id[i]) + " left the domain box at step " +
                                std::to_string(step_) + " (t = " + g(t_) + " s): x = (" + g(x.x()) +
                                ", " + g(x.y()) + ", " + g(x.z()) + ") m; box (" + g(grid_.lo.x()) +
                                ", " + g(grid_.lo.y()) + ", " + g(grid_.lo.z()) + ") .. (" +
                                g(grid_.hi.x()) + ", " + g(grid_.hi.y()) + ", " + g(grid_.hi.z()) +
                                ") m — an unstable step or a missing wall",
                            step_, p_.id[i], describe_particle(i));
    }
  }
  grid_.bin(p_.x, ranges_.bounds(), threads_);
  std::vector<std::uint32_t> old_index;
  const bool first = rebuilds_ == 0;
  // with several ranges the second rebuild renumbers too: the first has no lists yet to find
  // the ranges' edges by (group_range_edges)
  const bool regroup = threads_ > 1 && rebuilds_ == 1;
  if (allow_reorder &&
      (first || regroup || step_ - last_reorder_step_ >= config_.reorder_interval_steps)) {
    // Morton (Z-order) of the cells: neighbours in all three directions stay close in memory
    // (cell order with x fastest puts the particles of the next z layer a whole layer away,
    // which is much slower once the arrays leave the cache: bench/RESULTS.md, "Figures behind
    // the code's design")
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
    const auto nx = static_cast<std::uint32_t>(grid_.nx), ny = static_cast<std::uint32_t>(grid_.ny);
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < ni; ++k) {
      const std::uint32_t c = grid_.cell_of[static_cast<std::size_t>(k)];
      keyed[static_cast<std::size_t>(k)] = {morton3(c % nx, (c / nx) % ny, c / (nx * ny)),
                                            static_cast<std::uint32_t>(k)};
    }
    std::sort(keyed.begin(), keyed.end());
    if (threads_ > 1 && !first) ranges_.group_edges(keyed, pairs_, wall_contacts_);
    bool identity = true;
    for (std::size_t k = 0; k < n && identity; ++k) identity = keyed[k].second == k;
    last_reorder_step_ = step_;
    if (!identity) {
      old_index.resize(n);
      for (std::size_t k = 0; k < n; ++k) old_index[k] = keyed[k].second;
      p_.permute(old_index);
      for (std::size_t i = 0; i < n; ++i) index_of_id_[p_.id[i]] = static_cast<std::uint32_t>(i);
      for (StepExtension* e : extensions_) e->on_reorder(old_index);
      grid_.bin(p_.x, ranges_.bounds(), threads_);
      ++reorders_;
    }
  }
  std::swap(pairs_, pairs_old_);
  std::swap(wall_contacts_, wall_contacts_old_);
  lost_.clear();
  build_pair_list(p_, grid_, skin_, pairs_old_, old_index, pairs_, threads_, ranges_.bounds(), scratch_,
                  lost_);
  build_wall_list(p_, elements_, wall_state_, skin_, wall_contacts_old_, old_index, wall_contacts_,
                  threads_, ranges_.bounds(), scratch_);
  x_at_build_.resize(n);
  for_each_range(ranges_.bounds(), n, threads_, [&](std::size_t b, std::size_t e) {
    std::copy(p_.x.begin() + static_cast<std::ptrdiff_t>(b), p_.x.begin() + static_cast<std::ptrdiff_t>(e),
              x_at_build_.begin() + static_cast<std::ptrdiff_t>(b));
  });
  for (auto& s : wall_state_) {
    s.offset_at_build = s.offset;
    s.angle_at_build = s.angle;
  }
  ranges_.partition(pairs_, wall_contacts_, buffers_);
  derive_classes();  // bonded entries renumbered, or dropped with their pair (lost_pairs())
  rebuild_requested_ = false;
  ++rebuilds_;
}

}  // namespace thixodem::dem
