#include "io/table.hpp"

#include <cstdio>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace thixodem::io {

void Table::add_column(std::string name, std::vector<double> values) {
  if (!columns.empty() && values.size() != rows())
    throw std::logic_error("Table::add_column: column '" + name + "' has " +
                           std::to_string(values.size()) + " rows, table has " +
                           std::to_string(rows()));
  names.push_back(std::move(name));
  columns.push_back(std::move(values));
}

const std::vector<double>& Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  throw std::out_of_range("Table: no column '" + name + "'");
}

std::string csv_header(const Table& table) {
  std::string s;
  for (std::size_t i = 0; i < table.names.size(); ++i) {
    if (i) s += ',';
    s += table.names[i];
  }
  s += '\n';
  return s;
}

std::string csv_rows(const Table& table, std::size_t first, std::size_t end) {
  std::string s;
  char buf[32];
  for (std::size_t r = first; r < end; ++r) {
    for (std::size_t i = 0; i < table.columns.size(); ++i) {
      if (i) s += ',';
      std::snprintf(buf, sizeof buf, "%.17g", table.columns[i][r]);
      s += buf;
    }
    s += '\n';
  }
  return s;
}

std::string to_csv(const Table& table) { return csv_header(table) + csv_rows(table, 0, table.rows()); }

void write_csv(const std::filesystem::path& target, const Table& table) {
  write_text_atomically(target, to_csv(table));
}

}  // namespace thixodem::io
