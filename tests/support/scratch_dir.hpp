#pragma once
// A fresh scratch directory of one test: under the system's temporary directory, with a name
// no other process or test shares (mkdtemp), so that suites run at the same time on one
// machine (two build directories, ctest -j) never write into each other's files; removed with
// its contents when the object goes.
#include <stdlib.h>

#include <cerrno>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace test_support {

class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    const std::string pattern =
        (std::filesystem::temp_directory_path() / ("thixodem_test_" + name + "_XXXXXX")).string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()) == nullptr)
      throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
    path_ = buf.data();
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  operator const std::filesystem::path&() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& p) const { return path_ / p; }

 private:
  std::filesystem::path path_;
};

}  // namespace test_support
