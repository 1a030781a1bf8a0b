#include "io/input_error.hpp"

namespace thixodem::io {
namespace {
std::string format(const std::string& file, std::optional<long> line, const std::string& key,
                   const std::string& problem) {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line) s += ":" + std::to_string(*line);
  s += ": ";
  if (!key.empty()) s += "key '" + key + "': ";
  s += problem;
  return s;
}
}  // namespace

InputError::InputError(std::string file, std::optional<long> line, std::string key,
                       std::string problem)
    : std::runtime_error(format(file, line, key, problem)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)),
      problem_(std::move(problem)) {}

}  // namespace thixodem::io
