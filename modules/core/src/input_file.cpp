#include "volmesh/core/input_file.hpp"

#include <sys/stat.h>

#include <string>
#include <system_error>

#include "volmesh/core/error.hpp"

namespace volmesh {

namespace fs = std::filesystem;

namespace {

// What a stat() mode is, when it is something a reader must not open; empty for a file or a folder.
std::string special_kind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a named pipe (FIFO)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "";
}

void refuse_special(const fs::path& path, const struct stat& st, const std::string& within) {
  const std::string kind = special_kind(st.st_mode);
  if (!kind.empty())
    throw Error(ErrorCode::NoInput, path.string() + ": is " + kind + within + ", not a regular file: volmesh reads only files (and DICOM folders of them)");
}

}  // namespace

void check_input_file(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;  // missing or unreachable: the reader's own message
  refuse_special(path, st, "");
  if (!S_ISDIR(st.st_mode)) return;
  std::error_code ec;
  for (auto it = fs::directory_iterator(path, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    struct stat entry {};
    if (::stat(it->path().c_str(), &entry) == 0) refuse_special(it->path(), entry, " in the folder " + path.string());
  }
}

}  // namespace volmesh
