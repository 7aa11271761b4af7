#include "io/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "io/io_error.h"

namespace ks {
namespace {

std::string failure(const std::string& what, const std::filesystem::path& file) {
  return fmt::format("{} {}: {}", what, file.string(), std::strerror(errno));
}

// Writes every byte to `fd`, resuming after a partial write; false on an error (errno says which).
bool write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t written = ::write(fd, bytes.data(), bytes.size());
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(written));
  }
  return true;
}

void sync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw IoError(failure("cannot open", path));
  const bool synced = ::fsync(fd) == 0;
  const std::string why = synced ? "" : failure("cannot sync", path);
  ::close(fd);
  if (!synced) throw IoError(why);
}

}  // namespace

void write_file_atomically(const std::filesystem::path& file, std::string_view bytes) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(failure("cannot create", temporary));
  const bool written = write_all(fd, bytes) && ::fsync(fd) == 0;
  std::string why = written ? "" : failure("cannot write", temporary);
  if (::close(fd) != 0 && why.empty()) why = failure("cannot write", temporary);
  if (!why.empty()) {
    ::unlink(temporary.c_str());
    throw IoError(why);
  }
  std::error_code error;
  std::filesystem::rename(temporary, file, error);
  if (error) {
    ::unlink(temporary.c_str());
    throw IoError(
        fmt::format("cannot rename {} to {}: {}", temporary.string(), file.string(), error.message()));
  }
  sync_path(file.parent_path().empty() ? "." : file.parent_path(), O_RDONLY | O_DIRECTORY);
}

void sync_file(const std::filesystem::path& file) {
  sync_path(file, O_RDONLY);
}

}  // namespace ks
