// Reporter: the one channel through which long library operations talk to their front end.
// Library code never prints; it logs, reports progress per stage, and polls for cancellation here. The CLI
// draws a progress bar, the Slicer module prints <filter-progress>, a batch job writes a log file.
#pragma once

#include <string_view>

namespace volmesh {

enum class LogLevel { Debug, Info, Warning };

class Reporter {
 public:
  virtual ~Reporter() = default;

  // A human-readable line. Warnings are also collected into the run's report by the pipeline.
  virtual void log(LogLevel level, std::string_view message);

  // `stage` is a short fixed name ("read", "oracle", "refine", "pump", "write"); `fraction` in [0, 1],
  // never decreasing within a stage (an estimate where the total is not known in advance); `detail` the
  // stage's counts in words ("120000 vertices, 3000 facets and 900 cells queued"), possibly empty.
  // Called often: implementations should be cheap and rate-limit their own drawing.
  virtual void progress(std::string_view stage, double fraction, std::string_view detail = {});

  // True once the user asked to stop. Polled by long loops; must be cheap and safe from any thread.
  virtual bool cancel_requested() const;

  // Throws Error(ErrorCode::Cancelled) naming `stage` if cancellation was requested.
  void throw_if_cancelled(std::string_view stage) const;
};

// A Reporter that ignores everything and never cancels: the default for library calls.
Reporter& null_reporter();

}  // namespace volmesh
