#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace thixodem::io {
namespace fs = std::filesystem;

fs::path temporary_name_for(const fs::path& target) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  return dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()));
}

void write_atomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path tmp = temporary_name_for(target);
  try {
    write(tmp);
    fs::rename(tmp, target);
  } catch (const WriteError& e) {  // named by the file a user knows, not its temporary
    std::error_code ec;
    fs::remove(tmp, ec);
    if (e.file == tmp) throw WriteError(target, e.action, e.code);
    throw;
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);  // best effort: never leave the temporary behind
    throw;
  }
}

void write_text_atomically(const fs::path& target, const std::string& text) {
  write_atomically(target, [&](const fs::path& tmp) { write_file_checked(tmp, text.data(), text.size()); });
}

namespace {
std::string errno_name(int code) {
  switch (code) {
    case ENOSPC: return "ENOSPC";
    case EDQUOT: return "EDQUOT";
    case EFBIG: return "EFBIG";
    case EIO: return "EIO";
    case EROFS: return "EROFS";
    case EACCES: return "EACCES";
    default: return "errno " + std::to_string(code);
  }
}

// write(2) until every byte is out; false with errno set on an error (EINTR retried).
bool write_all(int fd, const char* bytes, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, bytes, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {  // no progress: treat as a full device
      errno = ENOSPC;
      return false;
    }
    bytes += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}
}  // namespace

WriteError::WriteError(const fs::path& f, const std::string& a, int c)
    : std::runtime_error("cannot " + a + " " + f.string() + ": " + std::strerror(c) + " (" +
                         errno_name(c) + ")" +
                         (c == ENOSPC || c == EDQUOT || c == EFBIG
                              ? "; free space on that file system (or choose another output directory "
                                "with -o) and run again"
                              : "")),
      code(c),
      file(f),
      action(a) {}

void write_file_checked(const fs::path& path, const char* bytes, std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError(path, "create", errno);
  if (!write_all(fd, bytes, size)) {
    const int err = errno;
    ::close(fd);
    throw WriteError(path, "write", err);
  }
  if (::close(fd) != 0) throw WriteError(path, "write", errno);
}

void append_file_checked(const fs::path& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError(path, "open for appending", errno);
  const off_t before = ::lseek(fd, 0, SEEK_END);
  if (before < 0 || !write_all(fd, text.data(), text.size())) {
    const int err = errno;
    if (before >= 0 && ::ftruncate(fd, before) != 0) {
      // the cut failed too: nothing more can be done; the error below names the file
    }
    ::close(fd);
    throw WriteError(path, "append to", err);
  }
  if (::close(fd) != 0) throw WriteError(path, "append to", errno);
}

std::size_t remove_stale_temporaries(const fs::path& target) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = "." + target.filename().string() + ".tmp.";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0) stale.push_back(e.path());
  }
  std::size_t removed = 0;
  for (const fs::path& p : stale)
    if (fs::remove(p, ec)) ++removed;
  return removed;
}

DirectoryLock::DirectoryLock(const fs::path& dir, const std::string& lock_name) : file_(dir / lock_name) {
  fs::create_directories(dir);
  fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error("cannot open the lock file " + file_.string() + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw DirectoryBusy(dir.string() + " is being written by another running thixodem (it holds " +
                          file_.string() + "): wait for it to end or choose another output directory");
    throw std::runtime_error("cannot lock " + file_.string() + ": " + std::strerror(err));
  }
  // the holder's pid, for a person looking at the directory (the lock, not this text, decides)
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t n = ::pwrite(fd_, pid.data(), pid.size(), 0);
    (void)n;  // informative only
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace thixodem::io
