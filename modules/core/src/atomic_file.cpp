#include "volmesh/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "volmesh/core/error.hpp"

namespace volmesh {

namespace fs = std::filesystem;

AtomicOutput::AtomicOutput(fs::path target) : target_(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  fs::path folder = target_.parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(ErrorCode::CannotCreateOutput,
                target_.string() + ": cannot write, folder " + folder.string() + " does not exist");
  // The target's name keeps its end (writers read the format off the extension), cut at the front so that
  // the temporary's name fits where the target's does: a legal 250-character name failed with the prefix.
  const std::string prefix = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-";
  const std::string name = target_.filename().string();
  constexpr std::size_t kMaxName = 255;  // NAME_MAX of Linux file systems, bytes
  temporary_ = folder / (prefix + (prefix.size() + name.size() <= kMaxName ? name : name.substr(prefix.size() + name.size() - kMaxName)));
}

AtomicOutput::~AtomicOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(temporary_, ec);
}

void AtomicOutput::commit() {
  std::error_code ec;
  if (!fs::exists(temporary_, ec))
    throw Error(ErrorCode::CannotCreateOutput, target_.string() + ": the writer produced no output");
  // Written bytes can still fail to reach the disk (space found missing at write-back, a quota): fsync
  // reports it before the rename makes the file the target.
  if (fs::is_regular_file(temporary_, ec)) {
    const int fd = ::open(temporary_.c_str(), O_RDONLY | O_CLOEXEC);
    const int synced = fd < 0 ? -1 : ::fsync(fd);
    const int error = errno;
    if (fd >= 0) ::close(fd);
    if (synced != 0)
      throw Error(ErrorCode::CannotCreateOutput, target_.string() + ": write failed (disk full?): " + std::strerror(error));
  }
  fs::rename(temporary_, target_, ec);
  if (ec) throw Error(ErrorCode::CannotCreateOutput, target_.string() + ": cannot rename output into place: " + ec.message());
  committed_ = true;
}

}  // namespace volmesh
