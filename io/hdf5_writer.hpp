#pragma once
// Thin helpers over the HDF5 C++ API (1.10 on Debian 12): datasets from std::vector, string
// attributes, and tables as one dataset per column. Every file carries the thixodem version and
// git hash as root attributes (see write_provenance).
#include <H5Cpp.h>

#include <string>
#include <vector>

#include "io/table.hpp"

namespace thixodem::io {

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
