#pragma once
// Atomic output: every result file is first written under a temporary name in the same
// directory and renamed over the target only once it is complete, so an interrupted or failed
// run never leaves a partial file where a user (or a script) expects a result.
#include <filesystem>
#include <functional>
#include <string>

namespace thixodem::io {

// Calls `write(tmp_path)`; `write` must create and close the file at tmp_path. On success the
// file is renamed to `target` (same filesystem, so rename is atomic). If `write` throws, the
// temporary is removed and the exception propagates; `target` is untouched.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// Convenience for text outputs (CSV, JSON, XDMF).
void write_text_atomically(const std::filesystem::path& target, const std::string& text);

// The temporary name used for `target` (exposed for tests): "<dir>/.<name>.tmp.<pid>".
std::filesystem::path temporary_name_for(const std::filesystem::path& target);

}  // namespace thixodem::io
