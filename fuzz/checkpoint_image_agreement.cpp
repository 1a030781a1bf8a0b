// The fuzz target reads a checkpoint from memory (io::read_dem_checkpoint_image), `thixodem dem
// --restart` from its file (io::read_dem_checkpoint). This test holds the two to one outcome on
// every committed input of fuzz/corpus/fuzz_checkpoint (real checkpoints, their mutations, the
// findings): both accept it with the same world state (every field of the world checkpoint, bit
// for bit, along dem::describe_world_checkpoint, and the run's plan, output position and
// sections), or both refuse it with the same problem. So what the fuzzer finds through the
// image holds for the file reader a user meets.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "dem/world_checkpoint.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/input_error.hpp"

namespace {
using namespace thixodem;
namespace fs = std::filesystem;

template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};

// Every field of a world checkpoint appended as its bytes, with its name.
struct FieldBytes {
  std::string out;
  template <class T>
  void raw(const T* p, std::size_t n) {
    out.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
  template <class T>
  void field(const std::string& name, const T& v, dem::CheckpointRows = dem::CheckpointRows::any) {
    out += name;
    out += '=';
    if constexpr (std::is_same_v<T, std::string>) {
      out += v;
    } else if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      raw(&v, 1);
    } else if constexpr (std::is_same_v<T, dem::Vec3> || std::is_same_v<T, Eigen::Matrix3d>) {
      raw(v.data(), static_cast<std::size_t>(v.size()));
    } else if constexpr (std::is_same_v<T, dem::ContactParams>) {
      const double p[5] = {v.k_n, v.k_s, v.C_n, v.C_s, v.friction};
      raw(p, 5);
    } else if constexpr (is_vector<T>::value) {
      using E = typename T::value_type;
      const std::size_t n = v.size();
      raw(&n, 1);
      if constexpr (std::is_same_v<E, dem::Vec3>) {
        for (const dem::Vec3& x : v) raw(x.data(), 3);
      } else {
        static_assert(std::is_trivially_copyable_v<E>);
        if (n > 0) raw(v.data(), n);
      }
    } else {
      static_assert(sizeof(T) == 0, "no byte form for this checkpoint field type");
    }
    out += ';';
  }
  template <class Body>
  void group(const std::string& name, Body&& body) {
    out += name + "{";
    body();
    out += "}";
  }
  template <class E, class Body>
  void each(const std::string& name, const std::vector<E>& items, Body&& body) {
    group(name, [&] {
      for (const E& item : items) group("item", [&] { body(item); });
    });
  }
};

// What a reader made of an input: the refusal's problem, or the state it read as bytes.
struct Outcome {
  std::optional<std::string> refused;
  std::string state;
};

std::string state_bytes(const io::DemCheckpoint& c) {
  FieldBytes b;
  dem::describe_world_checkpoint(c.world, b);
  const io::DemCheckpointMeta& m = c.meta;
  b.field("scene_text", m.scene_text);
  b.field("scene_source", m.scene_source);
  b.field("scene_name", m.scene_name);
  b.field("version", m.version);
  b.field("git_hash", m.git_hash);
  b.field("record_every", m.record_every);
  b.field("snapshot_every", m.snapshot_every);
  b.field("checkpoint_every", m.checkpoint_every);
  b.field("end_step", m.end_step);
  b.field("run_id", c.output.run_id);
  b.field("snapshots", c.output.snapshots);
  b.field("series_rows", c.output.series_rows);
  b.field("bonds", c.extensions.bonds.has_value());
  b.field("clumps", c.extensions.clumps.has_value());
  for (const std::string& s : c.sections) b.field("section", s);
  return b.out;
}

template <class Read>
Outcome outcome(Read&& read) {
  try {
    return {std::nullopt, state_bytes(read())};
  } catch (const io::InputError& e) {
    return {e.problem(), {}};
  }
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const char* dir = argv[1];
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::size_t accepted = 0, failures = 0;
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const Outcome from_file = outcome([&] { return io::read_dem_checkpoint(f); });
    const Outcome from_image =
        outcome([&] { return io::read_dem_checkpoint_image(bytes.data(), bytes.size(), f.string()); });
    if (from_file.refused != from_image.refused || from_file.state != from_image.state) {
      ++failures;
      std::fprintf(stderr, "%s: the readers disagree\n  file:  %s\n  image: %s\n", f.string().c_str(),
                   from_file.refused ? from_file.refused->c_str() : "accepted",
                   from_image.refused ? from_image.refused->c_str() : "accepted");
    }
    if (!from_file.refused) ++accepted;
  }
  std::printf("%zu inputs (%zu accepted), %zu disagreements\n", files.size(), accepted, failures);
  return files.empty() || accepted == 0 || failures > 0 ? 1 : 0;
}
