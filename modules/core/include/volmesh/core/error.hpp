// volmesh::Error: the one exception type library code throws.
// Every message names what is at fault (a file, a parameter, a value) in one line, so a front end can print
// it as is; the code says what kind of failure it was, and maps to a sysexits-style exit status.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace volmesh {

enum class ErrorCode {
  InvalidArgument,     // a parameter or option value is wrong (exit 64, EX_USAGE)
  BadData,             // an input exists but its content is unusable (exit 65, EX_DATAERR)
  NoInput,             // an input file or folder is missing or unreadable (exit 66, EX_NOINPUT)
  Internal,            // a bug or an unexpected library failure (exit 70, EX_SOFTWARE)
  CannotCreateOutput,  // an output cannot be written (exit 73, EX_CANTCREAT)
  Temporary,           // out of memory or another transient failure: retrying may work (exit 75, EX_TEMPFAIL)
  Cancelled,           // the Reporter asked to stop (exit 130, as after SIGINT)
};

// The process exit status a front end should return for an error of this code.
int exit_status(ErrorCode code) noexcept;

// A short stable name ("bad-data", "no-input", ...) for reports and JSON.
std::string_view to_string(ErrorCode code) noexcept;

class Error : public std::runtime_error {
 public:
  // `message` is one line; newlines in it are folded to "; " so callers can pass third-party text.
  Error(ErrorCode code, const std::string& message);

  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

// Folds a possibly multi-line third-party message into one line: trims each line, joins with "; ".
std::string one_line(std::string_view text);

}  // namespace volmesh
