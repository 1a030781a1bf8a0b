#pragma once
// Linked-cell contact search with a Verlet skin.
//
// CellGrid bins particle centres into cubic cells no smaller than the largest pair cut-off
// (2 r_max + skin), so every pair within reach lies in the same or one of the 26 neighbouring
// cells. Binning is a stable counting sort (O(N)) by cell index (x fastest, then y, then z).
// The renumbering for cache locality does not use that order: World's rebuild
// (dem/world_lists.cpp) sorts the particles by the Morton (Z-order) code of their cells and,
// with several threads, groups each range's edge particles at its ends
// (ThreadRanges::group_edges).
// Centres outside the grid box are clamped into the border cells: that keeps the search
// correct (clamping never separates two cells that were neighbours), only slower.
//
// build_pair_list / build_wall_list make the half pair list and the particle–wall candidate
// list of dem/pair_list.hpp and carry each contact's history (touching flag, ξ, state,
// law_slot) over from the previous lists, also across a renumbering. Cost O(N) per build,
// parallel over chunks of the threads' particle ranges, each thread its own range first
// (dem/range_chunks.hpp); a chunk's entries do not depend on who builds it, so the lists do
// not depend on the thread count or the ranges at all.
//
// Bonded pairs are kept whatever their distance: a parallel bond holds across any gap until it
// breaks (docs/BONDS_CLUMPS.md §7.4), so an old entry with PairState::bonded that the cell
// search no longer finds (the particles moved farther apart than r_i + r_j + skin) is appended
// to the row of its old owner (mapped through old_index), with its state, law_slot and history.
// Each pair still appears once (the search finds a pair within reach from exactly one owner,
// and a pair beyond reach only through this carry). Pairs inside one clump are never kept.
#include <cstdint>
#include <span>
#include <vector>

#include "dem/pair_list.hpp"
#include "dem/particles.hpp"
#include "dem/range_chunks.hpp"
#include "dem/wall_state.hpp"

namespace thixodem::dem {

struct CellGrid {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  double cell = 0.0;  // edge length, m
  int nx = 1, ny = 1, nz = 1;
  std::vector<std::uint32_t> cell_start;  // size cells()+1
  std::vector<std::uint32_t> items;       // particle indices grouped by cell, ascending in a cell
  std::vector<std::uint32_t> cell_of;     // cell of each particle

  // Cells of edge >= min_cell covering [lo, hi]; the edge grows if more than max_cells would
  // be needed (a huge, sparse domain).
  void configure(const Vec3& box_lo, const Vec3& box_hi, double min_cell, std::size_t max_cells);
  std::size_t cells() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  std::uint32_t cell_index(const Vec3& x) const;
  // The cells of each of `threads` ranges' centres are found on that range's thread
  // (for_each_range of dem/range_chunks.hpp); the counting sort is serial.
  void bin(std::span<const Vec3> x, std::span<const std::uint32_t> ranges = {}, int threads = 1);

 private:
  std::vector<std::uint32_t> fill_;  // the counting sort's cursors, reused between bins
};

// A pair whose PairState was not `dispersed` in the old list but that is no longer within
// reach (the particles separated by more than the skin between two builds).
struct LostPair {
  std::uint32_t id_i, id_j;  // persistent ids
  PairState state;
  std::int32_t law_slot;
};

struct BuildScratch {
  RangeChunks chunks;                                 // the sweeps' chunks (dem/range_chunks.hpp)
  std::vector<std::vector<std::uint32_t>> per_chunk;  // entries of each chunk, reused between builds
  std::vector<std::uint32_t> chunk_start;             // first entry of each chunk
  std::vector<std::uint8_t> old_found;
  std::vector<std::uint32_t> new_of_old;  // inverse of old_index (bonded pairs carried beyond reach)
};

// `old_index` maps new index → index in `old` (empty: no renumbering since `old` was built).
// `ranges`: the threads' particle ranges (b_0 = 0 <= … <= b_threads = n; empty or stale: equal
// ones); each thread builds its own range's rows first (dem/range_chunks.hpp).
void build_pair_list(const Particles& p, const CellGrid& grid, double skin, const PairList& old,
                     std::span<const std::uint32_t> old_index, PairList& out, int threads,
                     std::span<const std::uint32_t> ranges, BuildScratch& scratch,
                     std::vector<LostPair>& lost);

void build_wall_list(const Particles& p, const std::vector<WallElementWorld>& elements,
                     const std::vector<WallSetState>& sets, double skin, const WallContactList& old,
                     std::span<const std::uint32_t> old_index, WallContactList& out, int threads,
                     std::span<const std::uint32_t> ranges, BuildScratch& scratch);

}  // namespace thixodem::dem
