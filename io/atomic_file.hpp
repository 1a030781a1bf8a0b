#pragma once
// Atomic output: every result file is first written under a temporary name in the same
// directory and renamed over the target only once it is complete, so an interrupted or failed
// run never leaves a partial file where a user (or a script) expects a result. A run that is
// killed (kill -9, out of memory) cannot remove its temporaries; the next run that takes the
// directory's lock (DirectoryLock) removes them (remove_stale_temporaries).
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace thixodem::io {

// Calls `write(tmp_path)`; `write` must create and close the file at tmp_path. On success the
// file is renamed to `target` (same filesystem, so rename is atomic). If `write` throws, the
// temporary is removed and the exception propagates; `target` is untouched.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// Convenience for text outputs (CSV, JSON, XDMF).
void write_text_atomically(const std::filesystem::path& target, const std::string& text);

// A failed write to an output file (ENOSPC, EFBIG, EIO, ...): the message names the file and the
// system's reason ("No space left on device"); the commands exit 1 with it. `code` is the errno.
struct WriteError : std::runtime_error {
  WriteError(const std::filesystem::path& file, const std::string& action, int code);
  int code;
  std::filesystem::path file;  // as named in the message (a result's final name once known)
  std::string action;
};

// Every byte of `bytes` written to `path` (created or truncated) with write(2), each call's
// result checked, then close(2) checked: a short write or an error throws WriteError and
// removes nothing (the caller writes to a temporary). No buffered stream hides an error here.
void write_file_checked(const std::filesystem::path& path, const char* bytes, std::size_t size);

// Appends `text` to `path` (created if missing). All or nothing: a failed append is cut back
// to the file's previous length (ftruncate), so a file under its final name never ends in a
// half-written row; then WriteError.
void append_file_checked(const std::filesystem::path& path, const std::string& text);

// The temporary name used for `target` (exposed for tests): "<dir>/.<name>.tmp.<pid>".
std::filesystem::path temporary_name_for(const std::filesystem::path& target);

// Removes every temporary of `target` ("<dir>/.<name>.tmp.<any pid>"), whoever made it, and
// returns how many. Only safe while no other process writes `target`: call it holding the
// DirectoryLock of its directory.
std::size_t remove_stale_temporaries(const std::filesystem::path& target);

// An exclusive claim on a run directory for the life of the object: flock(2) on
// "<dir>/<lock_name>". The kernel drops the lock when the holder dies in any way (kill -9
// included), so holding it proves that no live run writes the directory and that every
// temporary found there is a dead run's. The lock file itself stays (removing it would race
// with a process that has it open). Throws DirectoryBusy if another process holds it.
class DirectoryLock {
 public:
  DirectoryLock(const std::filesystem::path& dir, const std::string& lock_name);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  int fd_ = -1;
};

struct DirectoryBusy : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace thixodem::io
