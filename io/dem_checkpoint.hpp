#pragma once
// The checkpoint of a DEM run (docs/DEM_IO.md "Checkpoint and restart"): the state needed to
// continue, nothing more. Its size depends on the world (particles, contacts, walls), never on
// how long the run has gone: the outputs written so far are not in it (they are appended to
// the run's output files, io/dem_output.hpp); it only says where they stood, so that a restart
// can cut them back to that point.
//
//   DIR/checkpoint.h5   written atomically (io/atomic_file.hpp: a temporary name, then rename)
//     root attributes   thixodem_version, git_hash, format = "thixodem DEM checkpoint",
//                       format_version, scene_source, scene_name, record_every,
//                       snapshot_every, checkpoint_every, end_step; step, time_s, particles,
//                       threads (for a reader's eye; /world holds the state)
//     /scenario         the scene text (a dataset: any size; io::write_provenance)
//     /world/           everything dem::World::checkpoint() holds, bit for bit, along the one
//                       description dem::describe_world_checkpoint (dem/world_checkpoint.hpp)
//     /output           attributes run_id, snapshots; dataset series_rows: where the
//                       outputs stood (io::DemOutputPosition)
//     /bonds, /break_log, /clumps   the bond network and the clumps (io/bonds_clumps_h5.hpp),
//                       when the run has them
//     /sections/<name>/ state of other parts of a run (a coupled loop), when given
//
// Reading refuses a damaged or foreign file with an io::InputError naming the file and what is
// missing or inconsistent (exit status 2).
#include <H5Cpp.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dem/world.hpp"
#include "dem/world_checkpoint.hpp"
#include "io/bonds_clumps_h5.hpp"
#include "io/dem_output.hpp"

namespace thixodem::io {

// 3: the contact laws carry the rolling resistance (7 values), the lists their rolling moments.
// 4: sealed (io/sealed_file.hpp: the SHA-256 of the file in its HDF5 user block, checked
//    before HDF5 reads it); an unsealed file, as every earlier format is, is refused.
inline constexpr int dem_checkpoint_format_version = 4;

struct DemCheckpointMeta {
  std::string scene_text, scene_source, scene_name;
  std::uint64_t record_every = 1, snapshot_every = 1;
  std::uint64_t checkpoint_every = 0;  // 0 = only at the end
  std::uint64_t end_step = 0;          // where the scene's run ends
  // read back only (written from the build): provenance of the file
  std::string version, git_hash;
};

// State that another part of a run keeps in the same checkpoint, in the group
// /sections/<name> (a coupled loop: its kinetics state and macro-step position). `write` fills
// the group; read it back with read_checkpoint_section.
struct CheckpointSection {
  std::string name;
  std::function<void(H5::Group&)> write;
};

struct DemCheckpoint {
  dem::WorldCheckpoint world;
  DemCheckpointMeta meta;
  DemOutputPosition output;          // where the outputs stood when it was written
  BondsClumpsCheckpoint extensions;  // empty when the run had no bonds / clumps
  std::vector<std::string> sections;  // names of the groups under /sections
};

// Writes world.checkpoint() with `meta`, the output position and the bond network / clumps
// (when not null) and `sections` to `file`, atomically. Throws std::runtime_error on I/O errors.
void write_dem_checkpoint(const std::filesystem::path& file, const dem::World& world,
                          const DemCheckpointMeta& meta, const DemOutputPosition& output,
                          const dem::BondNetwork* bonds = nullptr,
                          const dem::ClumpSystem* clumps = nullptr,
                          const std::vector<CheckpointSection>& sections = {});

// The same checkpoint written into memory only (io::in_memory_file): run once at the start, so
// that anything the writer refuses for this world (an over-long name) is refused before the
// run, not at its first checkpoint. Throws std::runtime_error as write_dem_checkpoint would.
void trial_dem_checkpoint(const dem::World& world, const DemCheckpointMeta& meta,
                          const DemOutputPosition& output, const dem::BondNetwork* bonds = nullptr,
                          const dem::ClumpSystem* clumps = nullptr,
                          const std::vector<CheckpointSection>& sections = {});

// Reads a checkpoint file; every problem (not HDF5, not a checkpoint, another format version,
// a missing dataset or attribute, wrong sizes or types) is an InputError naming the file and
// the item: "FILE: key 'checkpoint': /world/pairs/xi_m is missing".
DemCheckpoint read_dem_checkpoint(const std::filesystem::path& file);

// The same reader over the bytes of a checkpoint file already in memory (an HDF5 file image,
// opened read-only with the core driver; nothing touches the disk), with the same checks and
// errors; `name` stands for the file in them. Used by the fuzz target (fuzz/fuzz_checkpoint).
DemCheckpoint read_dem_checkpoint_image(const void* bytes, std::size_t size, const std::string& name);

// Hands the group /sections/<name> of a checkpoint file to `read` (InputError if absent).
void read_checkpoint_section(const std::filesystem::path& file, const std::string& name,
                             const std::function<void(const H5::Group&)>& read);

}  // namespace thixodem::io
