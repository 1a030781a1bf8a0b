#pragma once
// Errors in user input (scenario files, command-line values). The command line maps every
// InputError to exit status 2 and prints what() — which always names the file, the line (when
// known), the key and what was expected, so that a user can fix the input without reading code.
#include <optional>
#include <stdexcept>
#include <string>

namespace thixodem::io {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::optional<long> line, std::string key, std::string problem);

  const std::string& file() const noexcept { return file_; }
  std::optional<long> line() const noexcept { return line_; }
  const std::string& key() const noexcept { return key_; }
  const std::string& problem() const noexcept { return problem_; }  // what() without file, line, key

 private:
  std::string file_;
  std::optional<long> line_;
  std::string key_;
  std::string problem_;
};

// Exit status for bad input, shared by every subcommand.
inline constexpr int exit_bad_input = 2;

}  // namespace thixodem::io
