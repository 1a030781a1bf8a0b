#pragma once
// Thin helpers over the HDF5 C++ API (1.10 on Debian 12): datasets from std::vector, string
// attributes, texts of any size, tables as one dataset per column, virtual datasets that
// concatenate rows of datasets in other files, and in-memory files for trial writes. Every file
// carries the thixodem version and git hash as root attributes and the scenario text as the
// root dataset `scenario` (see write_provenance).
#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/table.hpp"

namespace thixodem::io {

// The form a user's name (a wall's) takes in HDF5 paths and column names: every character other
// than A-Z a-z 0-9 _ replaced by '_', "" by "wall". Two names that give the same form would
// collide in the file: the scene readers refuse them.
std::string hdf5_safe_name(const std::string& name);

// The HDF5 memory type of a C++ element type (the array readers and writers of io/ use it).
template <class T>
const H5::PredType& h5_type();
template <>
inline const H5::PredType& h5_type<double>() { return H5::PredType::NATIVE_DOUBLE; }
template <>
inline const H5::PredType& h5_type<std::uint8_t>() { return H5::PredType::NATIVE_UINT8; }
template <>
inline const H5::PredType& h5_type<std::uint32_t>() { return H5::PredType::NATIVE_UINT32; }
template <>
inline const H5::PredType& h5_type<std::uint64_t>() { return H5::PredType::NATIVE_UINT64; }
template <>
inline const H5::PredType& h5_type<std::int32_t>() { return H5::PredType::NATIVE_INT32; }

void write_dataset(H5::Group& group, const std::string& name, const std::vector<double>& values);
void write_dataset(H5::Group& group, const std::string& name, const std::vector<int>& values);
// Row-major rows x cols.
void write_dataset_2d(H5::Group& group, const std::string& name, const std::vector<double>& values,
                      std::size_t rows, std::size_t cols);
void write_dataset_2d(H5::Group& group, const std::string& name, const std::vector<int>& values,
                      std::size_t rows, std::size_t cols);

// A string attribute. HDF5 keeps attributes in the object header, where one message is limited
// to 64 KiB: for names, units and short descriptions only. Texts a user supplies (a scene, a
// scenario, labels) go through write_text.
void write_attribute(H5::H5Object& object, const std::string& name, const std::string& value);
void write_attribute(H5::H5Object& object, const std::string& name, double value);

// A text of any size as a scalar fixed-length string dataset `group/name` (h5py:
// f[name][()].decode()). read_text reads it back (std::runtime_error if it is not text).
void write_text(H5::Group& group, const std::string& name, const std::string& text);
std::string read_text(const H5::Group& group, const std::string& name);
// Why a stored text (`what` names it in the message) cannot be read as the writers store texts
// (one fixed-length value, not longer than its file), or nullopt. read_text and
// read_string_attribute check it first: HDF5's C++ API allocates a text's stated size before it
// reads, so a damaged size would otherwise allocate any amount.
std::optional<std::string> stored_text_problem(const H5::DataSet& ds, const std::string& what);
std::optional<std::string> stored_text_problem(const H5::Attribute& a, const std::string& what);

// Each column of `table` becomes a dataset `group/<column name>`.
void write_table(H5::Group& group, const Table& table);

// Root attributes thixodem_version and git_hash, and the scenario text (may be empty) as the
// root dataset `scenario` (a dataset, so that a scene of any size fits).
void write_provenance(H5::H5File& file, const std::string& scenario_text);

std::vector<double> read_dataset(const H5::Group& group, const std::string& name);
std::string read_string_attribute(const H5::H5Object& object, const std::string& name);
// A double attribute as write_attribute stores it; std::runtime_error if it is another type or
// not a single value (a damaged file).
double read_number_attribute(const H5::H5Object& object, const std::string& name);

// ---- virtual datasets: rows gathered from datasets in other files --------------------------
// One source of a virtual dataset: the first `rows` elements of the 1-D dataset `dataset`
// (which has `source_rows` elements) in `file` (a path relative to the virtual dataset's file,
// searched beside it first: HDF5 looks in the directory of the file holding the virtual
// dataset before the working directory), placed at rows [first_row, first_row + rows) of the
// virtual dataset, in column `column` when it has two dimensions.
struct VirtualRows {
  std::string file, dataset;
  hsize_t source_rows = 0, rows = 0, first_row = 0;
  hsize_t column = 0;
};
// A virtual dataset of `total_rows` rows (cols = 0: one-dimensional) of doubles filled from
// `sources`; elements no source covers (a source file deleted) read as NaN, never as a number.
void write_virtual_rows(H5::Group& group, const std::string& name, hsize_t total_rows, hsize_t cols,
                        const std::vector<VirtualRows>& sources);

// ---- trial writes ----------------------------------------------------------------------------
// An HDF5 file held in memory only (the core driver, no backing store): a writer can be run
// once at the start of a run against it, so that anything it would refuse (an over-long
// attribute, an unusual name) is refused then and not after hours of stepping.
H5::H5File in_memory_file(const std::string& name);
// The same with a name of its own (a process-wide counter): several may be open at once.
H5::H5File new_in_memory_file(const std::string& what);

// Opens the bytes of a whole HDF5 file, held in memory, read-only (the core driver; nothing is
// written to disk). The caller keeps `bytes` alive while the file is open. A reader checks the
// bytes' seal first (io/sealed_file.hpp): only then may libhdf5 decode them.
H5::H5File open_file_image(const void* bytes, std::size_t size);

// ---- checked writes of whole files ---------------------------------------------------------------
// Every HDF5 result file is built in memory (in_memory_file) and its bytes written to disk by
// io::write_file_checked: the HDF5 library never meets a failing disk (on ENOSPC it would leave a
// half-flushed file open that its exit handler H5close then crashes on), and a full disk is one
// checked write(2) that names the file and the reason (io::WriteError, exit 1).
// write_h5_image writes the current image of the open file `f` to `path`, sealed: every file of
// in_memory_file has an HDF5 user block of io::seal_block_bytes, where the SHA-256 of the rest
// goes (io/sealed_file.hpp), so that a reader can refuse a damaged file before HDF5 decodes it.
void write_h5_image(H5::H5File& f, const std::filesystem::path& path);
// Calls fill(file) on a fresh in-memory file, then writes its image atomically to `target`
// (io::write_atomically: a temporary, then rename). H5::Exception becomes std::runtime_error
// naming `target`.
void write_h5_atomically(const std::filesystem::path& target, const std::function<void(H5::H5File&)>& fill);

}  // namespace thixodem::io
