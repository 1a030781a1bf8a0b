#pragma once
// A small column table (time series, work-precision rows): written as CSV for spreadsheets and
// as one HDF5 dataset per column for scripts and ParaView.
#include <filesystem>
#include <string>
#include <vector>

namespace thixodem::io {

struct Table {
  std::vector<std::string> names;           // column names, with units: "t_s", "x_f"
  std::vector<std::vector<double>> columns; // columns[i].size() is the same for every i

  void add_column(std::string name, std::vector<double> values);
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  const std::vector<double>& column(const std::string& name) const;  // throws if absent
};

// CSV with a header line; numbers in round-trip precision (%.17g). Written atomically.
void write_csv(const std::filesystem::path& target, const Table& table);
std::string to_csv(const Table& table);
// The pieces of to_csv, for a CSV appended as rows arrive: the header line, and the lines of
// rows [first, end) (to_csv = csv_header + csv_rows(0, rows)).
std::string csv_header(const Table& table);
std::string csv_rows(const Table& table, std::size_t first, std::size_t end);

}  // namespace thixodem::io
