#pragma once
// Thin helpers over the HDF5 C++ API (1.10 on Debian 12): datasets from std::vector, string
// attributes, and tables as one dataset per column. Every file carries the thixodem version and
// git hash as root attributes (see write_provenance).
#include <H5Cpp.h>

#include <cstdint>
#include <string>
#include <vector>

#include "io/table.hpp"

namespace thixodem::io {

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

void write_attribute(H5::H5Object& object, const std::string& name, const std::string& value);
void write_attribute(H5::H5Object& object, const std::string& name, double value);

// Each column of `table` becomes a dataset `group/<column name>`.
void write_table(H5::Group& group, const Table& table);

// Root attributes: thixodem_version, git_hash, and the scenario text (may be empty).
void write_provenance(H5::H5File& file, const std::string& scenario_text);

std::vector<double> read_dataset(const H5::Group& group, const std::string& name);
std::string read_string_attribute(const H5::H5Object& object, const std::string& name);

}  // namespace thixodem::io
