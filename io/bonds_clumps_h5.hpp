#pragma once
// HDF5 and XDMF output of the bond network and the rigid clumps, and their checkpoint.
//
// One group format serves both the snapshots and the checkpoint: a snapshot's "bonds" and
// "clumps" groups hold the complete state (every BondState field, the law, every ClumpBody
// field), so any snapshot can restart the bond/clump part bit-exactly, plus derived fields for
// viewing (stresses, ratios, ω, the polyline connectivity). docs/BONDS_CLUMPS.md §7.10 lists every
// dataset with its unit.
//
//   <parent>/bonds/       id_i, id_j (uint32, persistent ids; n from i to j), nodes (B×2 uint32,
//                         rows of the particle datasets: the XDMF polyline), status, break_mode
//                         (uint8), radius_m, area_m2, I_m4, J_m4, created_s, broken_s, F_n_N
//                         (> 0 compressive), F_s_N (B×3), M_n_Nm, M_s_Nm (B×3), normal (B×3),
//                         sigma_Pa, tau_Pa, sigma_ratio, tau_ratio, touching (uint8);
//                         attributes k_n_N_per_m, k_s_N_per_m, sigma_c_Pa, tau_c_Pa,
//                         radius_coefficient, count
//   <parent>/break_log/   one row per ended bond: t_s, id_i, id_j, cause (uint8, legend in the
//                         attribute cause_names), sigma_ratio, tau_ratio, F_n_N, F_s_N, M_n_Nm,
//                         M_s_Nm, created_s, point_m (K×3)
//   <parent>/clumps/      per clump: mass_kg, x_com_m (C×3), v_com_m_s, q_wxyz (C×4, body →
//                         world), principal_moments_kg_m2 (C×3), L_kg_m2_s (C×3), force_N,
//                         torque_Nm, omega_rad_s (C×3), member_begin (C+1 uint64);
//                         per member: member_id (uint32), member_radius_m, member_mass_kg,
//                         member_offset_body_m (M×3), member_clump (uint32)
#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "dem/bond_network.hpp"
#include "dem/clump_system.hpp"
#include "io/dem_output.hpp"

namespace thixodem::dem {
class World;
}

namespace thixodem::io {

// How the snapshot writer orders its particle rows (the polyline indexes them).
enum class ParticleRows : std::uint8_t {
  by_index,  // row = current particle index (the order of World::particles())
  by_id,     // row = persistent id
};

// ---- snapshot pieces (the caller owns the file and the parent group) ----
void write_bond_network(H5::Group& parent, const dem::World& world, const dem::BondNetwork& net,
                        ParticleRows rows = ParticleRows::by_index);
void write_break_log(H5::Group& parent, const dem::BondNetwork& net);
void write_clumps(H5::Group& parent, const dem::World& world, const dem::ClumpSystem& clumps);
// Into the snapshot's particle group: "state" (int32 ParticleClass: 0 dispersed,
// 1 flocculated, 2 clumped) and "clump" (int32, −1 = free), in `rows` order.
void write_particle_state(H5::Group& particles, const dem::World& world,
                          ParticleRows rows = ParticleRows::by_index);

// ---- checkpoint ----
struct BondsClumpsCheckpoint {
  std::optional<dem::BondNetworkCheckpoint> bonds;
  std::optional<dem::ClumpSystemCheckpoint> clumps;
};
// Reads back the "bonds" (+ "break_log") and "clumps" groups under `parent` (each optional).
BondsClumpsCheckpoint read_bonds_clumps(const H5::Group& parent);
// A whole checkpoint file (written atomically): root groups bonds, break_log, clumps, the
// provenance attributes, and the time and step of the world as root attributes.
void save_bonds_clumps_checkpoint(const std::filesystem::path& file, const dem::World& world,
                                  const dem::BondNetwork* net, const dem::ClumpSystem* clumps);
BondsClumpsCheckpoint load_bonds_clumps_checkpoint(const std::filesystem::path& file);

// ---- XDMF (XDMF 2 text, ParaView's "Xdmf Reader") ----
// A <Grid> of the bond network: a Polyline topology (2 nodes per element) over the particle
// positions, with the bonds' σ/σ_c, τ/τ_c, F_n and |F_s| as cell attributes. `h5_file` is the
// name the .xmf uses for the .h5 (relative to the .xmf), `bonds_group` the HDF path written by
// write_bond_network (e.g. "/snapshot_000010/bonds"), `positions` the (N×3) position dataset of
// the same snapshot. Returns "" when there are no bonds (an empty topology upsets ParaView).
std::string xdmf_bond_network_grid(const std::string& h5_file, const std::string& bonds_group,
                                   const std::string& positions, std::size_t particle_count,
                                   std::size_t bond_count, const std::string& grid_name = "bonds");
// Two node <Attribute>s for the particle grid: "state" (colour by dispersed / flocculated /
// clumped) and "clump", reading write_particle_state's datasets under `particles_group`.
std::string xdmf_particle_state_attributes(const std::string& h5_file,
                                           const std::string& particles_group,
                                           std::size_t particle_count);

// The snapshot hook for io/dem_output.hpp's DemOutput (add_hook): each snapshot group
// /snapshots/NNNNNN gets "bonds", "break_log" (the whole log so far) and "clumps", and the
// XDMF time step gets the bond network grid over the snapshot's position_m (rows by persistent
// id, as DemOutput writes them). Particle state colour needs nothing more: DemOutput already
// writes class_id and clump per particle and lists them as attributes.
class BondsClumpsSnapshotHook final : public DemSnapshotHook {
 public:
  // Either may be null. Not owned; they must outlive the output.
  BondsClumpsSnapshotHook(const dem::BondNetwork* net, const dem::ClumpSystem* clumps)
      : net_(net), clumps_(clumps) {}
  DemSnapshotXdmf write(H5::Group& snapshot, const dem::World& world, const std::string& h5_name,
                        const std::string& snapshot_path, std::size_t particles) override;

 private:
  const dem::BondNetwork* net_;
  const dem::ClumpSystem* clumps_;
};

}  // namespace thixodem::io
