#include "dem/neighbor_grid.hpp"
#include "dem/thread_local_buffer.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace thixodem::dem {

void CellGrid::configure(const Vec3& box_lo, const Vec3& box_hi, double min_cell,
                         std::size_t max_cells) {
  lo = box_lo;
  hi = box_hi;
  cell = min_cell;
  const Vec3 ext = (hi - lo).cwiseMax(Vec3::Constant(min_cell));
  for (;;) {
    // counted in double first: a box of 1e35 m would overflow an int before the cap applies
    const double fx = std::max(1.0, std::floor(ext.x() / cell));
    const double fy = std::max(1.0, std::floor(ext.y() / cell));
    const double fz = std::max(1.0, std::floor(ext.z() / cell));
    if (fx * fy * fz <= static_cast<double>(max_cells)) {
      nx = static_cast<int>(fx);
      ny = static_cast<int>(fy);
      nz = static_cast<int>(fz);
      break;
    }
    cell *= 1.25;
  }
  // stretch cells to cover the box exactly (each edge >= min_cell since n = floor(ext/cell))
  cell = std::max({ext.x() / nx, ext.y() / ny, ext.z() / nz});
}

std::uint32_t CellGrid::cell_index(const Vec3& x) const {
  auto idx = [this](double v, double l, int n) {
    const double f = (v - l) / cell;
    int k = f < 0.0 ? 0 : (f >= n ? n - 1 : static_cast<int>(f));
    if (!(f == f)) k = 0;  // NaN: park it; the NaN check reports it
    return k;
  };
  const int ix = idx(x.x(), lo.x(), nx), iy = idx(x.y(), lo.y(), ny), iz = idx(x.z(), lo.z(), nz);
  return static_cast<std::uint32_t>((static_cast<std::size_t>(iz) * ny + iy) * nx + ix);
}

void CellGrid::bin(std::span<const Vec3> x, std::span<const std::uint32_t> ranges, int threads) {
  const std::size_t n = x.size(), nc = cells();
  cell_of.resize(n);
  // the cells of each thread's range on its thread (the divisions are most of the work, and
  // the centres are in that core's cache); the counting sort below is a sweep of increments
  for_each_range(ranges, n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) cell_of[i] = cell_index(x[i]);
  });
  cell_start.assign(nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start[cell_of[i] + 1];
  for (std::size_t c = 0; c < nc; ++c) cell_start[c + 1] += cell_start[c];
  items.resize(n);
  fill_.assign(cell_start.begin(), cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) items[fill_[cell_of[i]]++] = static_cast<std::uint32_t>(i);
}

namespace {

// start[c] = entries of the chunks before c (from their buffers' sizes); returns the total.
// The lists index entries with 32 bits: more than 2^32 - 1 entries is refused, not wrapped.
std::size_t chunk_starts(const std::vector<std::vector<std::uint32_t>>& per_chunk,
                         std::vector<std::uint32_t>& start) {
  start.resize(per_chunk.size());
  std::size_t acc = 0;
  for (std::size_t c = 0; c < per_chunk.size(); ++c) {
    start[c] = static_cast<std::uint32_t>(acc);
    acc += per_chunk[c].size();
  }
  if (acc > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("contact list of " + std::to_string(acc) +
                            " entries: more than the 2^32 - 1 that 32-bit offsets can index");
  return acc;
}

// In a parallel region: the row counts (offset[i + 1]) of the calling thread's ranges turned
// into offsets, each chunk from its first entry start[c] — on the range's own thread, where the
// pass reads them. Returns the largest count it saw. A barrier must follow before any thread
// reads a row that starts at another chunk's last offset.
std::uint32_t counts_to_offsets(const RangeChunks& chunks, const std::vector<std::uint32_t>& start,
                                std::vector<std::uint32_t>& offset) {
  std::uint32_t max_count = 0;
  for (int r = omp_get_thread_num(); r < chunks.ranges(); r += omp_get_num_threads())
    for (std::size_t c = chunks.first_chunk(r); c < chunks.first_chunk(r + 1); ++c) {
      std::uint32_t acc = start[c];
      for (std::size_t i = chunks.begin(c); i < chunks.end(c); ++i) {
        max_count = std::max(max_count, offset[i + 1]);
        acc += offset[i + 1];
        offset[i + 1] = acc;
      }
    }
  return max_count;
}

// Half of the 26 neighbour offsets: those after (0, 0, 0) in z-major lexicographic order.
constexpr int kForwardStencil[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},  {-1, -1, 1},
                                        {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},  {1, 0, 1},
                                        {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};

// Finds partner `partner` among the entries of `owner` in an old CSR list.
template <class IndexArray>
inline std::int64_t find_entry(const std::vector<std::uint32_t>& offset, const IndexArray& col,
                               std::uint32_t owner, std::uint32_t partner) {
  if (owner + 1 >= offset.size()) return -1;
  for (std::uint32_t e = offset[owner]; e < offset[owner + 1]; ++e)
    if (col[e] == partner) return e;
  return -1;
}

}  // namespace

void build_pair_list(const Particles& p, const CellGrid& grid, double skin, const PairList& old,
                     std::span<const std::uint32_t> old_index, PairList& out, int threads,
                     std::span<const std::uint32_t> ranges, BuildScratch& scratch,
                     std::vector<LostPair>& lost) {
  const std::size_t n = p.size();
  const int nt = std::max(1, threads);
  RangeChunks& chunks = scratch.chunks;
  chunks.reset(ranges, n, nt);
  scratch.per_chunk.resize(chunks.count());
  // sized only: pass 1 writes every row's count (a serial fill would pull the whole array,
  // written by the ranges' owners, into this core's cache)
  out.offset.resize(n + 1);
  out.offset[0] = 0;
  const bool renumbered = !old_index.empty();
  const bool have_old = old.offset.size() == (renumbered ? old_index.size() + 1 : n + 1) &&
                        old.entries() > 0;
  // Bonded pairs beyond reach are carried from the old list (only when it has special entries).
  const bool carry_bonded = have_old && old.special > 0;
  if (carry_bonded && renumbered) {
    scratch.new_of_old.resize(old_index.size());
    for (std::size_t k = 0; k < old_index.size(); ++k)
      scratch.new_of_old[old_index[k]] = static_cast<std::uint32_t>(k);
  }
  const std::uint32_t* const new_of_old = renumbered ? scratch.new_of_old.data() : nullptr;

  // Pass 1: candidates per particle, into the buffer of its chunk (partners in ascending cell
  // order: the same list whichever thread searches a chunk). offset[i + 1] = i's count.
#pragma omp parallel num_threads(nt)
  for (std::size_t c = 0; chunks.next(omp_get_thread_num(), c);) {
    ThreadLocalBuffer<std::uint32_t> local(scratch.per_chunk[c]);
    std::vector<std::uint32_t>& buf = local.get();
    const std::size_t b = chunks.begin(c), e = chunks.end(c);
    for (std::size_t i = b; i < e; ++i) {
      const Vec3 xi = p.x[i];
      const double ri = p.radius[i];
      const std::int32_t ci = p.clump[i];
      const std::uint32_t cell = grid.cell_of[i];
      const int ix = static_cast<int>(cell % static_cast<std::uint32_t>(grid.nx));
      const int iy = static_cast<int>((cell / static_cast<std::uint32_t>(grid.nx)) %
                                      static_cast<std::uint32_t>(grid.ny));
      const int iz = static_cast<int>(cell / static_cast<std::uint32_t>(grid.nx * grid.ny));
      std::uint32_t count = 0;
      auto scan = [&](std::size_t cc, bool same_cell) {
        for (std::uint32_t k = grid.cell_start[cc]; k < grid.cell_start[cc + 1]; ++k) {
          const std::uint32_t j = grid.items[k];
          if (same_cell && j <= i) continue;
          if (ci >= 0 && p.clump[j] == ci) continue;  // same clump: never a contact
          const double reach = ri + p.radius[j] + skin;
          if ((p.x[j] - xi).squaredNorm() < reach * reach) {
            buf.push_back(j);
            ++count;
          }
        }
      };
      // own cell (partners of higher index) + the 13 "forward" neighbour cells: each pair is
      // found exactly once, by its owner
      scan(cell, true);
      for (const auto& o : kForwardStencil) {
        const int x = ix + o[0], y = iy + o[1], z = iz + o[2];
        if (x < 0 || y < 0 || z < 0 || x >= grid.nx || y >= grid.ny || z >= grid.nz) continue;
        scan((static_cast<std::size_t>(z) * grid.ny + y) * grid.nx + x, false);
      }
      if (carry_bonded) {
        // the old owner's bonded partners that the search above cannot have found: beyond
        // reach (the same test as scan's, which is symmetric in i and j, so a pair is never
        // listed twice) and not in one clump
        const std::uint32_t oi = renumbered ? old_index[i] : static_cast<std::uint32_t>(i);
        for (std::uint32_t oe = old.offset[oi]; oe < old.offset[oi + 1]; ++oe) {
          if (old.state[oe] != PairState::bonded) continue;
          const std::uint32_t j = renumbered ? new_of_old[old.j[oe]] : old.j[oe];
          if (ci >= 0 && p.clump[j] == ci) continue;
          const double reach = ri + p.radius[j] + skin;
          if ((p.x[j] - xi).squaredNorm() < reach * reach) continue;  // found by the search
          buf.push_back(j);
          ++count;
        }
      }
      out.offset[i + 1] = count;
    }
  }

  const std::size_t total = chunk_starts(scratch.per_chunk, scratch.chunk_start);
  chunks.rearm();
  // sized only: every field of every entry is written in pass 2, in parallel
  out.j.resize(total);
  out.state.resize(total);
  out.touching.resize(total);
  out.xi.resize(total);
  out.roll.resize(total);
  out.law_slot.resize(total);
  out.sqrt_m_eff.resize(total);
  // pairs carrying a law state are tracked so that the ones that fall out of reach are reported
  const bool track_lost = carry_bonded;
  if (track_lost) scratch.old_found.assign(old.entries(), 0);
  std::size_t special = 0;
  std::uint32_t max_per_particle = 0;

  // Pass 2: counts to offsets (each chunk from its start), then the entries placed and their
  // history carried over from the old list.
#pragma omp parallel num_threads(nt) reduction(+ : special) reduction(max : max_per_particle)
  {
    max_per_particle = counts_to_offsets(chunks, scratch.chunk_start, out.offset);
#pragma omp barrier  // a chunk's first row starts at the offset the chunk before it wrote
    for (std::size_t c = 0; chunks.next(omp_get_thread_num(), c);) {
      const std::vector<std::uint32_t>& buf = scratch.per_chunk[c];
      const std::size_t b = chunks.begin(c), e = chunks.end(c);
      std::copy(buf.begin(), buf.end(), out.j.begin() + out.offset[b]);
      for (std::size_t i = b; i < e; ++i)
        for (std::uint32_t k = out.offset[i]; k < out.offset[i + 1]; ++k) {
          const double mi = p.mass[i], mj = p.mass[out.j[k]];
          out.sqrt_m_eff[k] = std::sqrt(mi * mj / (mi + mj));
          out.state[k] = PairState::dispersed;
          out.touching[k] = 0;
          out.xi[k].setZero();
          out.roll[k].setZero();
          out.law_slot[k] = -1;
        }
      if (!have_old) continue;
      for (std::size_t i = b; i < e; ++i) {
        const std::uint32_t oi = renumbered ? old_index[i] : static_cast<std::uint32_t>(i);
        for (std::uint32_t k = out.offset[i]; k < out.offset[i + 1]; ++k) {
          const std::uint32_t j = out.j[k];
          const std::uint32_t oj = renumbered ? old_index[j] : j;
          // the old owner is whichever of the two found the pair then
          bool same_owner = true;
          std::int64_t f = find_entry(old.offset, old.j, oi, oj);
          if (f < 0) {
            f = find_entry(old.offset, old.j, oj, oi);
            same_owner = false;
          }
          if (f < 0) continue;
          const auto fe = static_cast<std::size_t>(f);
          if (track_lost) scratch.old_found[fe] = 1;
          out.state[k] = old.state[fe];
          out.law_slot[k] = old.law_slot[fe];
          if (out.state[k] != PairState::dispersed || out.law_slot[k] >= 0) ++special;
          out.touching[k] = old.touching[fe];
          // ξ is "partner relative to owner"; the owner may have changed
          out.xi[k] = same_owner ? old.xi[fe] : Vec3(-old.xi[fe]);
          // the rolling moment is the owner's; the partner's is its negative
          out.roll[k] = same_owner ? old.roll[fe] : Vec3(-old.roll[fe]);
        }
      }
    }
  }

  out.special = special;
  out.max_per_particle = max_per_particle;
  if (track_lost) {
    // pairs with a law state that fell out of the list (no longer bonded: a pair state or slot
    // of another law beyond reach; bonded pairs now inside one clump): report them (the law
    // decides)
    const std::size_t n_old = old.offset.size() - 1;
    for (std::size_t a = 0; a < n_old; ++a)
      for (std::uint32_t e = old.offset[a]; e < old.offset[a + 1]; ++e)
        if (!scratch.old_found[e] && (old.state[e] != PairState::dispersed || old.law_slot[e] >= 0)) {
          const std::uint32_t na = renumbered ? new_of_old[a] : static_cast<std::uint32_t>(a);
          const std::uint32_t nb = renumbered ? new_of_old[old.j[e]] : old.j[e];
          lost.push_back({p.id[na], p.id[nb], old.state[e], old.law_slot[e]});
        }
  }
}

void build_wall_list(const Particles& p, const std::vector<WallElementWorld>& elements,
                     const std::vector<WallSetState>& sets, double skin, const WallContactList& old,
                     std::span<const std::uint32_t> old_index, WallContactList& out, int threads,
                     std::span<const std::uint32_t> ranges, BuildScratch& scratch) {
  const std::size_t n = p.size();
  const int nt = std::max(1, threads);
  RangeChunks& chunks = scratch.chunks;
  chunks.reset(ranges, n, nt);
  scratch.per_chunk.resize(chunks.count());
  // sized only: pass 1 writes every row's count (a serial fill would pull the whole array,
  // written by the ranges' owners, into this core's cache)
  out.offset.resize(n + 1);
  out.offset[0] = 0;
  const bool renumbered = !old_index.empty();
  const bool have_old = old.offset.size() == (renumbered ? old_index.size() + 1 : n + 1) &&
                        old.entries() > 0;
  const auto n_el = static_cast<std::uint32_t>(elements.size());
#pragma omp parallel num_threads(nt)
  for (std::size_t c = 0; chunks.next(omp_get_thread_num(), c);) {
    ThreadLocalBuffer<std::uint32_t> local(scratch.per_chunk[c]);
    std::vector<std::uint32_t>& buf = local.get();
    const std::size_t b = chunks.begin(c), e = chunks.end(c);
    for (std::size_t i = b; i < e; ++i) {
      std::uint32_t count = 0;
      const double reach = p.radius[i] + skin;
      for (std::uint32_t el = 0; el < n_el; ++el) {
        Vec3 point, normal;
        double dist;
        wall_closest_point(elements[el], sets[elements[el].set], p.x[i], point, normal, dist);
        if (dist < reach) {
          buf.push_back(el);
          ++count;
        }
      }
      out.offset[i + 1] = count;
    }
  }
  const std::size_t total = chunk_starts(scratch.per_chunk, scratch.chunk_start);
  chunks.rearm();
  out.element.resize(total);
  out.touching.resize(total);
  out.xi.resize(total);
  out.roll.resize(total);
#pragma omp parallel num_threads(nt)
  {
    counts_to_offsets(chunks, scratch.chunk_start, out.offset);
#pragma omp barrier  // a chunk's first row starts at the offset the chunk before it wrote
    for (std::size_t c = 0; chunks.next(omp_get_thread_num(), c);) {
      const std::vector<std::uint32_t>& buf = scratch.per_chunk[c];
      const std::size_t b = chunks.begin(c), e = chunks.end(c);
      std::copy(buf.begin(), buf.end(), out.element.begin() + out.offset[b]);
      for (std::size_t k = out.offset[b]; k < out.offset[e]; ++k) {
        out.touching[k] = 0;
        out.xi[k].setZero();
        out.roll[k].setZero();
      }
      if (!have_old) continue;
      for (std::size_t i = b; i < e; ++i) {
        const std::uint32_t oi = renumbered ? old_index[i] : static_cast<std::uint32_t>(i);
        for (std::uint32_t k = out.offset[i]; k < out.offset[i + 1]; ++k) {
          const std::int64_t f = find_entry(old.offset, old.element, oi, out.element[k]);
          if (f < 0) continue;
          out.touching[k] = old.touching[static_cast<std::size_t>(f)];
          out.xi[k] = old.xi[static_cast<std::size_t>(f)];
          out.roll[k] = old.roll[static_cast<std::size_t>(f)];
        }
      }
    }
  }
}

}  // namespace thixodem::dem
