// Running library code that may abort the process (GDCM fails assertions on damaged DICOM files, and
// Debian builds it with them) in a child process, so that the caller gets an error instead of dying.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace volmesh::detail {

// What became of the child.
struct ChildOutcome {
  bool completed = false;  // the child exited normally and the caller's receive() took a whole answer
  int signal = 0;          // the signal that ended the child, when it did not complete (0: it exited)
  int exit_status = 0;     // its exit status, when it exited
  std::string stderr_end;  // the last 4 KB the child wrote to stderr (an assertion's message, a sanitizer's report)
};

// Runs work(fd) in a fork()ed child, which writes its answer to fd, while the caller's receive(fd) reads
// it as it comes (a volume is never held whole in a buffer on either side) and returns whether it got a
// whole answer. The child shares nothing with the caller after the fork: whatever work() changes stays in
// the child. An exception escaping work() ends the child with exit status 70. Throws Error(Internal) if
// the child cannot be started.
ChildOutcome run_in_child(const std::function<void(int fd)>& work, const std::function<bool(int fd)>& receive);

// Exactly `size` bytes to or from a pipe (retrying interrupted and partial transfers); false at its end or
// on an error.
bool write_exact(int fd, const void* data, std::size_t size);
bool read_exact(int fd, void* data, std::size_t size);

// What stopped the child, from the end of its stderr: the last "Assertion `...' failed." message, or a
// sanitizer's SUMMARY line, or the last line; printable, at most 160 bytes.
std::string failure_message(const std::string& stderr_end);

// Whether a sanitizer (AddressSanitizer, UndefinedBehaviorSanitizer) stopped the child: a bug of volmesh's
// own, in a sanitizer build, not damage a library refused.
bool stopped_by_sanitizer(const std::string& stderr_end);

}  // namespace volmesh::detail
