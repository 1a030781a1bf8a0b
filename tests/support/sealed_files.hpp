#pragma once
// For tests that change an HDF5 file thixodem wrote (a dataset removed, a value set to NaN) to
// reach the checks beneath its seal: the changed file sealed again, as if thixodem had written
// it so (io/sealed_file.hpp). Without it the reader refuses the file at its seal.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

#include "io/sealed_file.hpp"

namespace test_support {

inline void reseal(const std::filesystem::path& file) {
  std::vector<char> bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  thixodem::io::seal_image(bytes);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("reseal: cannot write " + file.string());
}

}  // namespace test_support
