#pragma once
// For tests that change an HDF5 file thixodem wrote (a dataset removed, a value set to NaN) to
// reach the checks beneath its seal: the changed file sealed again, as if thixodem had written
// it so (io/sealed_file.hpp). Without it the reader refuses the file at its seal.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/sealed_file.hpp"
#include "tests/support/cli_process.hpp"

namespace test_support {

inline void reseal(const std::filesystem::path& file) {
  const std::string text = slurp(file);
  std::vector<char> bytes(text.begin(), text.end());
  thixodem::io::seal_image(bytes);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("reseal: cannot write " + file.string());
}

}  // namespace test_support
