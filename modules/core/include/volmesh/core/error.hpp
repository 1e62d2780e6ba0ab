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

  // An error about one parameter: `parameter` is the library's name for it (a field of a parameter struct,
  // "facet_size_mm"), `problem` says what is wrong with the value ("-1 must be >= 0"). what() reads
  // "facet_size_mm -1 must be >= 0"; each front end names the parameter its own way with message_naming()
  // (the command line's "--facet-size", the Slicer module's "--facetSize").
  Error(ErrorCode code, std::string parameter, const std::string& problem);

  ErrorCode code() const noexcept { return code_; }
  // The parameter at fault, or empty when the error is not about one.
  const std::string& parameter() const noexcept { return parameter_; }
  // The message with the parameter called `name`; what() when the error is not about a parameter.
  std::string message_naming(std::string_view name) const;
  // The same error about the same value, under another parameter name: for a layer that sets a lower
  // layer's parameter from one of its own (the pipeline's pump_target_angle_deg is the pumper's target).
  Error renamed(std::string parameter) const;

 private:
  ErrorCode code_;
  std::string parameter_, problem_;
};

// Folds a possibly multi-line third-party message into one line: trims each line, joins with "; ".
std::string one_line(std::string_view text);

// The first `max_bytes` bytes of `bytes`, safe to print on a terminal: every byte outside printable ASCII
// (control characters, NUL, escape sequences, non-ASCII) as \xNN, and "..." when cut. For messages that
// quote what a file or an argument holds, which may be binary.
std::string printable_excerpt(std::string_view bytes, std::size_t max_bytes = 40);

}  // namespace volmesh
