#include "curb/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace curb {
namespace {

// fsync of a file (by path) and of its directory, so that the rename survives a power loss.
Status Sync(const std::string& file) {
  const int fd = open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return DataLossError(file + ": cannot reopen to flush: " + std::strerror(errno));
  const int rc = fsync(fd);
  const int err = errno;
  close(fd);
  if (rc != 0) return DataLossError(file + ": cannot flush to disk: " + std::strerror(err));
  return Status::Ok();
}

void SyncDirectoryOf(const std::string& path) {
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  fsync(fd);
  close(fd);
}

}  // namespace

std::string TemporaryPathFor(const std::string& path) { return path + ".tmp." + std::to_string(getpid()); }

Status ReplaceFileAtomically(const std::string& path, const std::function<Status(const std::string& tmp)>& write) {
  const std::string tmp = TemporaryPathFor(path);
  Status status = write(tmp);
  if (status.ok()) status = Sync(tmp);
  if (status.ok() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    status = DataLossError(path + ": cannot rename " + tmp + " into place: " + std::strerror(errno));
  }
  if (!status.ok()) {
    std::remove(tmp.c_str());
    return status;
  }
  SyncDirectoryOf(path);
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  return ReplaceFileAtomically(path, [&](const std::string& tmp) -> Status {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) return NotFoundError(path + ": cannot write (" + std::strerror(errno) + ")");
    const bool written = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size();
    const bool closed = std::fclose(f) == 0;
    if (!written || !closed) return DataLossError(path + ": write failed");
    return Status::Ok();
  });
}

}  // namespace curb
