#pragma once
// The contact lists the force loop walks. Both are compressed-row (CSR) structures of arrays
// indexed by the owning particle's current index, rebuilt by dem/neighbor_grid.cpp when a
// particle (or a wall) has moved far enough to make them stale (Verlet skin), and both carry
// their per-contact history across rebuilds and re-orderings, keyed by the particle pair (or
// the particle and the wall element).
//
// PairList is a HALF list: each pair within r_i + r_j + skin appears once, in the row of its
// OWNER (the particle whose cell search found it: own cell with j > i, or one of the 13
// forward neighbour cells). After a renumbering in cell order most owners have i < j, but not
// all, and the owner of a pair can change at a rebuild — history is re-oriented then. Per
// entry (i = owner, j = partner):
//   j         partner index
//   state     PairState: which law the pair gets (one geometry, a law per pair state)
//   touching  the pair was in contact at the last evaluation (history valid)
//   xi        tangential spring of the viscous law, j relative to i, m
//   law_slot  index into the storage of a law that keeps more history than ξ (a parallel bond,
//             dem/bond_network.hpp); −1 = none. The list carries the slot across rebuilds; the law owns what
//             the slot points to.
//   sqrt_m_eff √(m_i m_j/(m_i + m_j)), kg^½, filled at each build (masses are constant between
//             builds): the dashpots need it and it saves a division and a square root per
//             contact in the hot loop.
// ξ is meaningful only while `touching` is set: a pair that separates just clears the flag and
// the next contact starts its spring from zero.
// Pairs of particles in the same clump are never listed (clump members do not interact).
#include <cstdint>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::dem {

enum class PairState : std::uint8_t {
  dispersed = 0,   // viscous damping contact (paper Fig. 1(a))
  bonded = 1,      // parallel bond (Fig. 1(b)), acting in parallel with the contact springs
  same_clump = 2,  // rigid bond (Fig. 1(c)): no force between them; dropped at the next rebuild
};

struct PairList {
  std::vector<std::uint32_t> offset;  // size N+1: entries of i are [offset[i], offset[i+1])
  std::vector<std::uint32_t> j;
  std::vector<PairState> state;
  std::vector<std::uint8_t> touching;
  std::vector<Vec3> xi;
  std::vector<Vec3> roll;  // rolling spring: moment on the owner, N·m (dem/contact_law_rolling.hpp)
  std::vector<std::int32_t> law_slot;
  std::vector<double> sqrt_m_eff;
  std::uint32_t max_per_particle = 0;  // longest row (sizes the contact pass scratch)
  std::size_t special = 0;  // entries with state != dispersed or a law slot (World keeps it)

  std::size_t entries() const { return j.size(); }
};

// Particle–wall candidates: entry e of particle i names a global wall element within r_i + skin.
struct WallContactList {
  std::vector<std::uint32_t> offset;  // size N+1
  std::vector<std::uint32_t> element;
  std::vector<std::uint8_t> touching;
  std::vector<Vec3> xi;  // tangential spring, particle relative to the wall, m
  std::vector<Vec3> roll;  // rolling spring: moment on the particle, N·m

  std::size_t entries() const { return element.size(); }
};

}  // namespace thixodem::dem
