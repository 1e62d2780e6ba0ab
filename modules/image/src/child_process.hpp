// Running library code that may abort the process (GDCM fails assertions on damaged DICOM files, and
// Debian builds it with them) in a child process, so that the caller gets an error instead of dying.
#pragma once

#include <functional>
#include <string>

namespace volmesh::detail {

// What became of the child.
struct ChildOutcome {
  bool completed = false;  // work() returned; its bytes are in `output`
  int signal = 0;          // the signal that ended the child, when it did not complete (0: it exited)
  int exit_status = 0;     // its exit status, when it exited without completing
  std::string output;
  std::string stderr_end;  // the last 4 KB the child wrote to stderr (an assertion's message, a sanitizer's report)
};

// Runs work() in a fork()ed child and returns the bytes it returned, or how the child ended. The child
// shares nothing with the caller after the fork: whatever work() changes stays in the child, so it must
// report everything through the bytes it returns. An exception escaping work() ends the child with exit
// status 70. Throws Error(Internal) if the child cannot be started.
ChildOutcome run_in_child(const std::function<std::string()>& work);

// What stopped the child, from the end of its stderr: the last "Assertion `...' failed." message, or a
// sanitizer's SUMMARY line, or the last line; printable, at most 160 bytes.
std::string failure_message(const std::string& stderr_end);

// Whether a sanitizer (AddressSanitizer, UndefinedBehaviorSanitizer) stopped the child: a bug of volmesh's
// own, in a sanitizer build, not damage a library refused.
bool stopped_by_sanitizer(const std::string& stderr_end);

}  // namespace volmesh::detail
