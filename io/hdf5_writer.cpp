#include "io/hdf5_writer.hpp"

#include <unistd.h>

#include <atomic>
#include <limits>
#include <optional>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/sealed_file.hpp"

#include "thixodem_version.hpp"

namespace thixodem::io {
namespace {
template <class T>
void write_nd(H5::Group& group, const std::string& name, const std::vector<T>& values,
              const H5::PredType& type, int rank, const hsize_t* dims) {
  H5::DataSpace space(rank, dims);
  H5::DSetCreatPropList props;
  hsize_t total = 1;
  for (int i = 0; i < rank; ++i) total *= dims[i];
  if (total >= 4096) {  // chunk + compress the large ones (snapshots); tiny ones stay contiguous
    std::vector<hsize_t> chunk(dims, dims + rank);
    chunk[0] = std::min<hsize_t>(chunk[0], 65536);
    props.setChunk(rank, chunk.data());
    props.setDeflate(4);
  }
  H5::DataSet ds = group.createDataSet(name, type, space, props);
  if (total > 0) ds.write(values.data(), type);
}

std::string without_trailing_nuls(std::string s) {
  while (!s.empty() && s.back() == '\0') s.pop_back();  // "" is stored as one NUL
  return s;
}
}  // namespace

std::string hdf5_safe_name(const std::string& name) {
  std::string s = name.empty() ? std::string("wall") : name;
  for (char& c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) c = '_';
  return s;
}

void write_dataset(H5::Group& group, const std::string& name, const std::vector<double>& values) {
  const hsize_t d[1] = {values.size()};
  write_nd(group, name, values, H5::PredType::NATIVE_DOUBLE, 1, d);
}
void write_dataset(H5::Group& group, const std::string& name, const std::vector<int>& values) {
  const hsize_t d[1] = {values.size()};
  write_nd(group, name, values, H5::PredType::NATIVE_INT, 1, d);
}
void write_dataset_2d(H5::Group& group, const std::string& name, const std::vector<double>& values,
                      std::size_t rows, std::size_t cols) {
  const hsize_t d[2] = {rows, cols};
  write_nd(group, name, values, H5::PredType::NATIVE_DOUBLE, 2, d);
}
void write_dataset_2d(H5::Group& group, const std::string& name, const std::vector<int>& values,
                      std::size_t rows, std::size_t cols) {
  const hsize_t d[2] = {rows, cols};
  write_nd(group, name, values, H5::PredType::NATIVE_INT, 2, d);
}

void write_attribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, value.empty() ? 1 : value.size());
  H5::DataSpace scalar(H5S_SCALAR);
  H5::Attribute a = object.createAttribute(name, type, scalar);
  a.write(type, value.empty() ? std::string(1, '\0') : value);
}

void write_attribute(H5::H5Object& object, const std::string& name, double value) {
  H5::DataSpace scalar(H5S_SCALAR);
  H5::Attribute a = object.createAttribute(name, H5::PredType::NATIVE_DOUBLE, scalar);
  a.write(H5::PredType::NATIVE_DOUBLE, &value);
}

void write_text(H5::Group& group, const std::string& name, const std::string& text) {
  H5::StrType type(H5::PredType::C_S1, text.empty() ? 1 : text.size());
  H5::DataSpace scalar(H5S_SCALAR);
  H5::DataSet ds = group.createDataSet(name, type, scalar);
  ds.write(text.empty() ? std::string(1, '\0') : text, type);
}

namespace {

// Why the text `object` (a dataset or an attribute; `what` names it) cannot be read as thixodem
// stores texts, or nullopt. HDF5's C++ API allocates the size the
// file states for a fixed-length text before it reads it, so a damaged size would allocate any
// amount: a text is read only when it is one fixed-length value whose bytes fit in its file.
template <class Object>
std::optional<std::string> text_problem(const Object& object, const std::string& what) {
  if (object.getTypeClass() != H5T_STRING) return what + " is not text";
  const H5::StrType type = object.getStrType();
  if (type.isVariableStr()) return what + " is a text of variable length (thixodem stores fixed-length texts)";
  if (object.getSpace().getSimpleExtentNpoints() != 1) return what + " holds more than one text";
  hsize_t file_bytes = 0;
  const hid_t file = H5Iget_file_id(object.getId());
  const bool sized = file >= 0 && H5Fget_filesize(file, &file_bytes) >= 0;
  if (file >= 0) H5Fclose(file);
  if (!sized || type.getSize() > file_bytes)
    return what + " states a text of " + std::to_string(type.getSize()) + " bytes, more than its file holds";
  return std::nullopt;
}

}  // namespace

std::optional<std::string> stored_text_problem(const H5::DataSet& ds, const std::string& what) {
  return text_problem(ds, what);
}
std::optional<std::string> stored_text_problem(const H5::Attribute& a, const std::string& what) {
  return text_problem(a, what);
}

std::string read_text(const H5::Group& group, const std::string& name) {
  H5::DataSet ds = group.openDataSet(name);
  if (const auto problem = text_problem(ds, "HDF5 dataset '" + name + "'")) throw std::runtime_error(*problem);
  std::string s;
  ds.read(s, ds.getStrType());
  return without_trailing_nuls(std::move(s));
}

void write_table(H5::Group& group, const Table& table) {
  for (std::size_t i = 0; i < table.names.size(); ++i)
    write_dataset(group, table.names[i], table.columns[i]);
}

void write_provenance(H5::H5File& file, const std::string& scenario_text) {
  write_attribute(file, "thixodem_version", std::string(thixodem::version));
  write_attribute(file, "git_hash", std::string(thixodem::git_hash));
  write_text(file, "scenario", scenario_text);
}

std::vector<double> read_dataset(const H5::Group& group, const std::string& name) {
  H5::DataSet ds = group.openDataSet(name);
  H5::DataSpace space = ds.getSpace();
  const auto n = static_cast<std::size_t>(space.getSimpleExtentNpoints());
  std::vector<double> v(n);
  if (n) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

std::string read_string_attribute(const H5::H5Object& object, const std::string& name) {
  H5::Attribute a = object.openAttribute(name);
  if (const auto problem = text_problem(a, "HDF5 attribute '" + name + "'")) throw std::runtime_error(*problem);
  std::string s;
  a.read(a.getStrType(), s);
  return s;
}

double read_number_attribute(const H5::H5Object& object, const std::string& name) {
  const H5::Attribute a = object.openAttribute(name);
  // the type write_attribute stores: a damaged header can give one whose bits reach past its
  // bytes (HDF5 1.10 then converts bits from beyond the value) or a dataspace of many values
  // (read() would write them all past `v`)
  if (!(a.getDataType() == H5::PredType::NATIVE_DOUBLE))
    throw std::runtime_error("HDF5 attribute '" + name + "' is not a number of the type thixodem writes (double)");
  if (a.getSpace().getSimpleExtentNpoints() != 1)
    throw std::runtime_error("HDF5 attribute '" + name + "' is not a single value");
  double v = 0.0;
  a.read(H5::PredType::NATIVE_DOUBLE, &v);
  return v;
}

void write_virtual_rows(H5::Group& group, const std::string& name, hsize_t total_rows, hsize_t cols,
                        const std::vector<VirtualRows>& sources) {
  const int rank = cols == 0 ? 1 : 2;
  const hsize_t dims[2] = {total_rows, cols};
  H5::DataSpace vspace(rank, dims);
  H5::DSetCreatPropList props;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  props.setFillValue(H5::PredType::NATIVE_DOUBLE, &nan);
  for (const VirtualRows& s : sources) {
    if (s.rows == 0) continue;
    if (s.rows > s.source_rows || s.first_row + s.rows > total_rows || (rank == 2 && s.column >= cols))
      throw std::logic_error("write_virtual_rows: source " + s.file + ":" + s.dataset + " does not fit " + name);
    const hsize_t src_dims[1] = {s.source_rows};
    H5::DataSpace src(1, src_dims);
    const hsize_t src_start[1] = {0}, src_count[1] = {s.rows};
    src.selectHyperslab(H5S_SELECT_SET, src_count, src_start);
    const hsize_t start[2] = {s.first_row, s.column}, count[2] = {s.rows, 1};
    vspace.selectHyperslab(H5S_SELECT_SET, count, start);
    if (H5Pset_virtual(props.getId(), vspace.getId(), s.file.c_str(), s.dataset.c_str(), src.getId()) < 0)
      throw H5::PropListIException("write_virtual_rows", "H5Pset_virtual failed for " + s.file + ":" + s.dataset);
  }
  vspace.selectAll();
  group.createDataSet(name, H5::PredType::NATIVE_DOUBLE, vspace, props);
}

H5::H5File in_memory_file(const std::string& name) {
  H5::FileAccPropList fapl;
  fapl.setCore(1 << 20, false);  // grow in 1 MiB steps; never written to disk
  H5::FileCreatPropList fcpl;
  fcpl.setUserblock(seal_block_bytes);  // where write_h5_image puts the seal (io/sealed_file.hpp)
  return H5::H5File(name, H5F_ACC_TRUNC, fcpl, fapl);
}

H5::H5File new_in_memory_file(const std::string& what) {
  static std::atomic<unsigned long long> counter{0};
  return in_memory_file("mem_" + what + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".h5");
}

H5::H5File open_file_image(const void* bytes, std::size_t size) {
  H5::FileAccPropList fapl;
  fapl.setCore(1 << 16, false);  // in memory only, never written back
  if (H5Pset_file_image(fapl.getId(), const_cast<void*>(bytes), size) < 0)
    throw H5::PropListIException("open_file_image", "H5Pset_file_image failed");
  // the core driver refuses to open an image under the name of an existing file, and HDF5
  // takes two open files of one name for the same file: a name of this process, never on disk
  static std::atomic<unsigned> images{0};
  const std::string name = "/nonexistent/thixodem-file-image-" + std::to_string(::getpid()) + "-" +
                           std::to_string(images++) + ".h5";
  return H5::H5File(name, H5F_ACC_RDONLY, H5::FileCreatPropList::DEFAULT, fapl);
}

void write_h5_image(H5::H5File& f, const std::filesystem::path& path) {
  if (H5Fflush(f.getId(), H5F_SCOPE_LOCAL) < 0)
    throw H5::FileIException("write_h5_image", "H5Fflush failed for " + path.string());
  const ssize_t size = H5Fget_file_image(f.getId(), nullptr, 0);
  if (size < 0) throw H5::FileIException("write_h5_image", "H5Fget_file_image failed for " + path.string());
  // the image HDF5 gives begins at the file's base address, after the user block that
  // in_memory_file reserved: the block is put in front of it and holds the seal
  std::vector<char> bytes(seal_block_bytes + static_cast<std::size_t>(size));
  if (H5Fget_file_image(f.getId(), bytes.data() + seal_block_bytes, static_cast<std::size_t>(size)) != size)
    throw H5::FileIException("write_h5_image", "H5Fget_file_image failed for " + path.string());
  seal_image(bytes);
  write_file_checked(path, bytes.data(), bytes.size());
}

void write_h5_atomically(const std::filesystem::path& target, const std::function<void(H5::H5File&)>& fill) {
  write_atomically(target, [&](const std::filesystem::path& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::H5File f = new_in_memory_file(target.filename().string());
      fill(f);
      write_h5_image(f, tmp);
      f.close();
    } catch (const H5::Exception& e) {
      throw std::runtime_error("HDF5 error writing " + target.string() + ": " + e.getDetailMsg());
    }
  });
}

}  // namespace thixodem::io
