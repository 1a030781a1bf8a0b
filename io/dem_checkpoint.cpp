#include "io/dem_checkpoint.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <new>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include <sys/resource.h>
#include <unistd.h>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/sealed_file.hpp"

namespace thixodem::io {
namespace {
namespace fs = std::filesystem;
using dem::CheckpointRows;
using dem::Vec3;

constexpr const char* kFormat = "thixodem DEM checkpoint";

std::string numbered(std::size_t k) {
  char b[32];
  std::snprintf(b, sizeof b, "%06zu", k);
  return b;
}

template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};

// The stored element type of an array element type: enums as their underlying integer.
template <class T>
using stored_t = typename std::conditional_t<std::is_enum_v<T>, std::underlying_type<T>,
                                             std::type_identity<T>>::type;

// The fields of a checkpoint's root: the run's plan and where its outputs stood (one list for
// the writer and the reader, as dem::describe_world_checkpoint is for the world).
template <class M, class F>
void describe_meta(M& m, F& f) {
  f.field("scene_source", m.scene_source);
  f.field("scene_name", m.scene_name);
  f.field("record_every", m.record_every);
  f.field("snapshot_every", m.snapshot_every);
  f.field("checkpoint_every", m.checkpoint_every);
  f.field("end_step", m.end_step);
}
template <class P, class F>
void describe_output_position(P& p, F& f) {
  f.field("run_id", p.run_id);
  f.field("snapshots", p.snapshots);
  f.field("series_rows", p.series_rows);
}

// ---- writing: every field to its HDF5 form --------------------------------------------------
// Arrays are contiguous and uncompressed: a checkpoint is written often and read once, and
// deflating it cost more than the stepping it protects (settle.toml: ~0.3 s per checkpoint
// deflated against ~0.03 s raw).
class FieldWriter {
 public:
  explicit FieldWriter(H5::Group g) : g_(std::move(g)) {}

  template <class T>
  void field(const std::string& name, const T& v, CheckpointRows = CheckpointRows::any) {
    if constexpr (std::is_same_v<T, std::string>) {
      write_attribute(g_, name, v);
    } else if constexpr (std::is_same_v<T, bool>) {
      u64(name, v ? 1 : 0);
    } else if constexpr (std::is_integral_v<T>) {
      u64(name, static_cast<std::uint64_t>(v));
    } else if constexpr (std::is_same_v<T, double>) {
      write_attribute(g_, name, v);
    } else if constexpr (std::is_same_v<T, Vec3>) {
      array(name, v.data(), 3, 1);
    } else if constexpr (std::is_same_v<T, Eigen::Matrix3d>) {
      array(name, v.data(), 9, 1);  // column-major, as Eigen stores it
    } else if constexpr (std::is_same_v<T, dem::ContactParams>) {
      const double p[7] = {v.k_n, v.k_s, v.C_n, v.C_s, v.friction, v.rolling_friction, v.rolling_damping};
      array(name, p, 7, 1);
    } else if constexpr (is_vector<T>::value) {
      using E = typename T::value_type;
      if constexpr (std::is_same_v<E, Vec3>) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        array(name, v.empty() ? nullptr : v.front().data(), v.size(), 3);
      } else {
        using S = stored_t<E>;
        static_assert(sizeof(S) == sizeof(E));
        array(name, reinterpret_cast<const S*>(v.data()), v.size(), 1);
      }
    } else {
      static_assert(sizeof(T) == 0, "no HDF5 form for this checkpoint field type");
    }
  }
  template <class Body>
  void group(const std::string& name, Body&& body) {
    H5::Group outer = g_;
    g_ = outer.createGroup(name);
    body();
    g_ = outer;
  }
  template <class E, class Body>
  void each(const std::string& name, const std::vector<E>& items, Body&& body) {
    group(name, [&] {
      u64("count", items.size());
      for (std::size_t k = 0; k < items.size(); ++k) group(numbered(k), [&] { body(items[k]); });
    });
  }

 private:
  void u64(const std::string& name, std::uint64_t value) {
    H5::DataSpace scalar(H5S_SCALAR);
    g_.createAttribute(name, H5::PredType::NATIVE_UINT64, scalar).write(H5::PredType::NATIVE_UINT64, &value);
  }
  template <class S>
  void array(const std::string& name, const S* data, std::size_t rows, std::size_t cols) {
    const hsize_t dims[2] = {rows, cols};
    H5::DataSpace space(cols == 1 ? 1 : 2, dims);
    H5::DataSet ds = g_.createDataSet(name, h5_type<S>(), space);
    if (rows * cols > 0) ds.write(data, h5_type<S>());
  }
  H5::Group g_;
};

// ---- reading, with the file and the item in every error ----------------------------------

class FieldReader {
 public:
  FieldReader(const fs::path& file, H5::Group g, std::string path)
      : file_(file.string()), g_(std::move(g)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(file_, std::nullopt, "checkpoint", problem);
  }

  template <class T>
  void field(const std::string& name, T& v, CheckpointRows rows = CheckpointRows::any) {
    if constexpr (std::is_same_v<T, std::string>) {
      v = text(name);
    } else if constexpr (std::is_same_v<T, bool>) {
      const std::uint64_t x = u64(name);
      if (x > 1) fail(where_attribute(name) + " = " + std::to_string(x) + " is not 0 or 1");
      v = x != 0;
    } else if constexpr (std::is_integral_v<T>) {
      const std::uint64_t x = u64(name);
      if (x > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
        fail(where_attribute(name) + " = " + std::to_string(x) + " is out of range");
      v = static_cast<T>(x);
    } else if constexpr (std::is_same_v<T, double>) {
      v = f64(name);
    } else if constexpr (std::is_same_v<T, Vec3>) {
      const auto a = array<double>(name, 1, 3);
      v = Vec3(a[0], a[1], a[2]);
    } else if constexpr (std::is_same_v<T, Eigen::Matrix3d>) {
      const auto a = array<double>(name, 1, 9);
      std::copy(a.begin(), a.end(), v.data());
    } else if constexpr (std::is_same_v<T, dem::ContactParams>) {
      const auto a = array<double>(name, 1, 7);
      v = dem::ContactParams{a[0], a[1], a[2], a[3], a[4], a[5], a[6]};
    } else if constexpr (is_vector<T>::value) {
      using E = typename T::value_type;
      const std::optional<std::size_t> n = expected_rows(rows);
      if constexpr (std::is_same_v<E, Vec3>) {
        const auto a = array<double>(name, 3, n);
        for (std::size_t i = 0; i < a.size(); ++i)
          if (!std::isfinite(a[i]))
            fail(path_ + "/" + name + " holds " + (a[i] > 0 ? "+inf" : "-inf") + " at row " + std::to_string(i / 3 + 1) +
                 ": the checkpoint is damaged; restart from an earlier one or run the scene again");
        v.resize(a.size() / 3);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
      } else {
        using S = stored_t<E>;
        const auto a = array<S>(name, 1, n);
        v.resize(a.size());
        for (std::size_t i = 0; i < a.size(); ++i) v[i] = static_cast<E>(a[i]);
      }
      set_rows(rows, v.size());
    } else {
      static_assert(sizeof(T) == 0, "no HDF5 form for this checkpoint field type");
    }
  }
  template <class Body>
  void group(const std::string& name, Body&& body) {
    const H5::Group outer = g_;
    const std::string outer_path = path_;
    g_ = open_group(name);
    path_ = path_ + "/" + name;
    body();
    g_ = outer;
    path_ = outer_path;
  }
  template <class E, class Body>
  void each(const std::string& name, std::vector<E>& items, Body&& body) {
    group(name, [&] {
      const std::uint64_t count = u64("count");
      if (count > 100000) fail(path_ + " count = " + std::to_string(count) + " is not plausible");
      items.resize(static_cast<std::size_t>(count));
      for (std::size_t k = 0; k < items.size(); ++k) group(numbered(k), [&] { body(items[k]); });
    });
  }

  H5::Group open_group(const std::string& name) const {
    if (!g_.nameExists(name)) fail(path_ + "/" + name + " is missing");
    return g_.openGroup(name);
  }
  std::string text_dataset(const std::string& name) const {
    if (!g_.nameExists(name)) fail(path_ + "/" + name + " is missing");
    const H5::DataSet ds = g_.openDataSet(name);
    if (const auto problem = stored_text_problem(ds, path_ + "/" + name)) fail(*problem);
    return read_text(g_, name);
  }
  std::string text(const std::string& name) const {
    need_attribute(name);
    H5::Attribute a = g_.openAttribute(name);
    if (const auto problem = stored_text_problem(a, where_attribute(name))) fail(*problem);
    std::string s;
    a.read(a.getStrType(), s);
    while (!s.empty() && s.back() == '\0') s.pop_back();  // write_attribute stores "" as one NUL
    return s;
  }
  std::uint64_t u64(const std::string& name) const {
    return scalar<std::uint64_t>(name, H5T_INTEGER, "an integer");
  }
  double f64(const std::string& name) const {
    const double x = scalar<double>(name, H5T_FLOAT, "a number");
    if (std::isnan(x)) fail(where_attribute(name) + " is NaN: the checkpoint is damaged");
    return x;
  }
  const H5::Group& current() const { return g_; }

 private:
  std::string where_attribute(const std::string& name) const {
    return "attribute '" + name + "' of " + (path_.empty() ? std::string("/") : path_);
  }
  void need_attribute(const std::string& name) const {
    if (!g_.attrExists(name)) fail(where_attribute(name) + " is missing");
  }
  template <class T>
  T scalar(const std::string& name, H5T_class_t type_class, const char* what) const {
    need_attribute(name);
    H5::Attribute a = g_.openAttribute(name);
    if (a.getTypeClass() != type_class) fail(where_attribute(name) + " is not " + what);
    if (!(a.getDataType() == h5_type<T>()))
      fail(where_attribute(name) + " is not " + what + " of the type thixodem writes (" + type_name<T>() + ")");
    // one value: a.read writes as many as the dataspace holds
    if (a.getSpace().getSimpleExtentNpoints() != 1) fail(where_attribute(name) + " is not a single value");
    T x{};
    a.read(h5_type<T>(), &x);
    return x;
  }
  // The element types the writer stores, native and plain. A damaged header can describe a
  // type of the right class and size whose bits (precision, offset) reach past its bytes, and
  // HDF5 1.10 converts such a type by reading bits from beyond the element (a different value
  // at every read): only the writer's own type is read.
  template <class T>
  static std::string type_name() {
    return std::string(std::is_floating_point_v<T> ? "float" : std::is_signed_v<T> ? "signed integer" : "unsigned integer") +
           " of " + std::to_string(sizeof(T)) + " bytes";
  }
  // A dataset of `cols` columns (1 = 1-D) whose element type is T's class and size; `rows`
  // checked when given.
  template <class T>
  std::vector<T> array(const std::string& name, std::size_t cols, std::optional<std::size_t> rows) const {
    const std::string item = path_ + "/" + name;
    if (!g_.nameExists(name)) fail(item + " is missing");
    H5::DataSet ds = g_.openDataSet(name);
    const H5T_class_t cls = ds.getTypeClass();
    const bool want_float = std::is_floating_point_v<T>;
    if ((want_float && cls != H5T_FLOAT) || (!want_float && cls != H5T_INTEGER) ||
        ds.getDataType().getSize() != sizeof(T) || !(ds.getDataType() == h5_type<T>()))
      fail(item + " has the wrong element type (expected " + type_name<T>() + ")");
    H5::DataSpace space = ds.getSpace();
    const int rank = space.getSimpleExtentNdims();
    hsize_t dims[2] = {0, 0};
    if (rank < 1 || rank > 2) fail(item + " has rank " + std::to_string(rank));
    space.getSimpleExtentDims(dims);
    const std::size_t r = dims[0];
    const std::size_t c = rank == 2 ? dims[1] : 1;
    if (c != cols) fail(item + " has " + std::to_string(c) + " columns, expected " + std::to_string(cols));
    if (rows && r != *rows)
      fail(item + " has " + std::to_string(r) + " rows, expected " + std::to_string(*rows));
    // a damaged header must not make us allocate without bound: 2^27 elements (1 GiB of
    // doubles) is far above any state in the DEM domain (2e6 particles, their contacts)
    if (static_cast<double>(r) * static_cast<double>(c) > static_cast<double>(std::size_t{1} << 27))
      fail(item + " has " + std::to_string(r) + " x " + std::to_string(c) + " elements: not plausible (damaged file?)");
    std::vector<T> v(r * c);
    if (!v.empty()) ds.read(v.data(), h5_type<T>());
    // no NaN is ever saved (the run faults first): one here is damage, refused now rather than
    // at the first step after the restore
    if constexpr (std::is_floating_point_v<T>)
      for (std::size_t i = 0; i < v.size(); ++i)
        if (std::isnan(v[i]))
          fail(item + " holds NaN at row " + std::to_string(i / c + 1) + ": the checkpoint is damaged; restart "
                      "from an earlier one or run the scene again");
    return v;
  }
  // The first array of a kind sets its count; the later ones must have it.
  std::optional<std::size_t> expected_rows(CheckpointRows rows) const {
    switch (rows) {
      case CheckpointRows::any:
        return std::nullopt;
      case CheckpointRows::particles_plus_one:
        if (counts_[index(CheckpointRows::particles)]) return *counts_[index(CheckpointRows::particles)] + 1;
        return std::nullopt;
      default:
        return counts_[index(rows)];
    }
  }
  void set_rows(CheckpointRows rows, std::size_t n) {
    if (rows == CheckpointRows::particles_plus_one) {
      if (!counts_[index(CheckpointRows::particles)] && n > 0) counts_[index(CheckpointRows::particles)] = n - 1;
    } else if (rows != CheckpointRows::any && !counts_[index(rows)]) {
      counts_[index(rows)] = n;
    }
  }
  static std::size_t index(CheckpointRows r) { return static_cast<std::size_t>(r); }

  std::string file_;
  H5::Group g_;
  std::string path_;
  std::optional<std::size_t> counts_[5];
};

void write_checkpoint_file(H5::H5File& f, const dem::WorldCheckpoint& c, const dem::World& world,
                           const DemCheckpointMeta& meta, const DemOutputPosition& output,
                           const dem::BondNetwork* bonds, const dem::ClumpSystem* clumps,
                           const std::vector<CheckpointSection>& sections) {
  write_provenance(f, meta.scene_text);
  FieldWriter root(f.openGroup("/"));
  root.field("format", std::string(kFormat));
  root.field("format_version", static_cast<std::uint64_t>(dem_checkpoint_format_version));
  describe_meta(meta, root);
  root.field("step", c.step);  // for a reader's eye: /world holds the state
  root.field("time_s", c.t_s);
  root.field("particles", c.size());
  root.field("threads", c.threads);
  root.group("world", [&] { dem::describe_world_checkpoint(c, root); });
  root.group("output", [&] { describe_output_position(output, root); });
  H5::Group g = f.openGroup("/");
  if (bonds) {
    write_bond_network(g, world, *bonds, ParticleRows::by_index);
    write_break_log(g, *bonds);
  }
  if (clumps) write_clumps(g, world, *clumps);
  if (!sections.empty()) {
    H5::Group all = f.createGroup("/sections");
    for (const CheckpointSection& s : sections) {
      H5::Group sg = all.createGroup(s.name);
      s.write(sg);
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

void write_dem_checkpoint(const fs::path& file, const dem::World& world, const DemCheckpointMeta& meta,
                          const DemOutputPosition& output, const dem::BondNetwork* bonds,
                          const dem::ClumpSystem* clumps, const std::vector<CheckpointSection>& sections) {
  const dem::WorldCheckpoint c = world.checkpoint();
  write_h5_atomically(file, [&](H5::H5File& f) {
    write_checkpoint_file(f, c, world, meta, output, bonds, clumps, sections);
  });
}

void trial_dem_checkpoint(const dem::World& world, const DemCheckpointMeta& meta, const DemOutputPosition& output,
                          const dem::BondNetwork* bonds, const dem::ClumpSystem* clumps,
                          const std::vector<CheckpointSection>& sections) {
  static std::atomic<unsigned> trials{0};
  const dem::WorldCheckpoint c = world.checkpoint();
  try {
    H5::Exception::dontPrint();
    H5::H5File f = in_memory_file("trial_checkpoint_" + std::to_string(::getpid()) + "_" +
                                  std::to_string(trials++) + ".h5");
    write_checkpoint_file(f, c, world, meta, output, bonds, clumps, sections);
    f.close();
  } catch (const H5::Exception& e) {
    throw std::runtime_error("HDF5 error in a trial write of the checkpoint (before the run): " + e.getDetailMsg());
  }
}

namespace {

#if defined(__SANITIZE_ADDRESS__)
#define THIXODEM_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define THIXODEM_ASAN 1
#endif
#endif

// The address space of the process capped for the life of the object at what it uses now plus
// 2 GiB plus 64 times the size of the file read. HDF5 takes the sizes of its internal heaps and
// buffers from the file's headers: a damaged checkpoint once made it allocate and clear 22 GB
// (and the restart was killed for memory) instead of failing. Under the cap such an allocation
// fails, HDF5 reports an error and the checkpoint is refused as damaged. Not under
// AddressSanitizer, which reserves terabytes of address space for its shadow memory.
class ReadMemoryCap {
 public:
  explicit ReadMemoryCap(const fs::path& file) {
    std::error_code ec;
    const auto bytes = fs::file_size(file, ec);
    if (!ec) apply(static_cast<double>(bytes));
  }
  explicit ReadMemoryCap(std::size_t bytes) { apply(static_cast<double>(bytes)); }
  ~ReadMemoryCap() {
    if (active_) ::setrlimit(RLIMIT_AS, &old_);
  }
  ReadMemoryCap(const ReadMemoryCap&) = delete;
  ReadMemoryCap& operator=(const ReadMemoryCap&) = delete;

 private:
  void apply([[maybe_unused]] double bytes) {
#ifndef THIXODEM_ASAN
    long pages = 0;
    std::ifstream statm("/proc/self/statm");
    if (!(statm >> pages) || ::getrlimit(RLIMIT_AS, &old_) != 0) return;
    const double used = static_cast<double>(pages) * static_cast<double>(::sysconf(_SC_PAGESIZE));
    const double cap = used + 2.0 * (1u << 30) + 64.0 * bytes;
    if (old_.rlim_cur != RLIM_INFINITY && static_cast<double>(old_.rlim_cur) <= cap) return;
    rlimit l = old_;
    l.rlim_cur = static_cast<rlim_t>(cap);
    active_ = ::setrlimit(RLIMIT_AS, &l) == 0;
#endif
  }
  rlimit old_{};
  bool active_ = false;
};

// Everything a checkpoint holds, read from the open file `f`; `file` names it in the errors.
DemCheckpoint read_open_checkpoint(H5::H5File& f, const fs::path& file) {
  const auto fail = [&](const std::string& problem) -> void {
    throw InputError(file.string(), std::nullopt, "checkpoint", problem);
  };
  DemCheckpoint c;
  FieldReader root(file, f.openGroup("/"), "");
  if (!f.attrExists("format") || root.text("format") != kFormat)
    fail("not a thixodem DEM checkpoint (root attribute format is not \"" + std::string(kFormat) + "\")");
  const std::uint64_t version = root.u64("format_version");
  if (version != static_cast<std::uint64_t>(dem_checkpoint_format_version))
    fail("format_version " + std::to_string(version) + " is not the supported " +
         std::to_string(dem_checkpoint_format_version) +
         (version < static_cast<std::uint64_t>(dem_checkpoint_format_version)
              ? " (written by an earlier thixodem, whose checkpoints carried the outputs; this one "
                "cannot continue its run)"
              : ""));
  DemCheckpointMeta& m = c.meta;
  m.scene_text = root.text_dataset("scenario");
  m.version = root.text("thixodem_version");
  m.git_hash = root.text("git_hash");
  describe_meta(m, root);
  if (m.record_every == 0 || m.snapshot_every == 0) fail("record_every and snapshot_every must be >= 1");
  root.group("world", [&] { dem::describe_world_checkpoint(c.world, root); });
  if (c.world.threads < 1 || c.world.threads > 64)
    fail("/world threads = " + std::to_string(c.world.threads) + " is not in 1..64");
  if (root.u64("step") != c.world.step) fail("the root attribute step disagrees with /world step");
  root.group("output", [&] { describe_output_position(c.output, root); });
  try {
    c.extensions = read_bonds_clumps(f.openGroup("/"));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail(std::string("bonds/clumps: ") + e.what());
  }
  if (f.nameExists("sections")) {
    const H5::Group s = f.openGroup("sections");
    for (hsize_t k = 0; k < s.getNumObjs(); ++k) c.sections.push_back(s.getObjnameByIdx(k));
  }
  f.close();
  return c;
}

// `open` opens the checkpoint and hands it to read_open_checkpoint; what HDF5 or the allocator
// throws on the way becomes the InputError of a damaged file.
template <class Open>
DemCheckpoint read_checkpoint_guarded(const fs::path& file, Open&& open) {
  const auto fail = [&](const std::string& problem) -> void {
    throw InputError(file.string(), std::nullopt, "checkpoint", problem);
  };
  try {
    H5::Exception::dontPrint();
    return open();
  } catch (const H5::Exception& e) {
    fail("HDF5 error while reading (" + e.getDetailMsg() + "): damaged file?");
  } catch (const std::bad_alloc&) {
    fail("reading it asks for more memory than a checkpoint of its size can need: the file is damaged");
  }
  throw std::logic_error("unreachable");
}

}  // namespace

DemCheckpoint read_dem_checkpoint(const fs::path& file) {
  const ReadMemoryCap cap(file);
  const std::vector<char> bytes = read_sealed_file(file, "checkpoint");
  return read_checkpoint_guarded(file, [&] {
    H5::H5File f = open_file_image(bytes.data(), bytes.size());
    return read_open_checkpoint(f, file);
  });
}

DemCheckpoint read_dem_checkpoint_image(const void* bytes, std::size_t size, const std::string& name) {
  const ReadMemoryCap cap(size);
  if (const auto problem = seal_problem(bytes, size)) throw InputError(name, std::nullopt, "checkpoint", *problem);
  return read_checkpoint_guarded(name, [&] {
    H5::H5File f = open_file_image(bytes, size);
    return read_open_checkpoint(f, name);
  });
}

void read_checkpoint_section(const fs::path& file, const std::string& name,
                             const std::function<void(const H5::Group&)>& read) {
  const ReadMemoryCap cap(file);
  const std::vector<char> bytes = read_sealed_file(file, "checkpoint");
  try {
    H5::Exception::dontPrint();
    H5::H5File f = open_file_image(bytes.data(), bytes.size());
    if (!f.nameExists("sections") || !f.openGroup("sections").nameExists(name))
      throw InputError(file.string(), std::nullopt, "checkpoint", "/sections/" + name + " is missing");
    read(f.openGroup("sections").openGroup(name));
  } catch (const H5::Exception& e) {
    throw InputError(file.string(), std::nullopt, "checkpoint",
                     "HDF5 error while reading /sections/" + name + " (" + e.getDetailMsg() + ")");
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {  // io::read_number_attribute on a damaged attribute
    throw InputError(file.string(), std::nullopt, "checkpoint", "/sections/" + name + ": " + e.what());
  }
}

}  // namespace thixodem::io
