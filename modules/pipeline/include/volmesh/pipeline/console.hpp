// Front-end side of the Reporter for a terminal or a log: a progress bar per stage when stderr is a
// terminal, plain timestamped lines when it is not (a log file, a batch job, a pipe), nothing with --quiet;
// warnings collected for the report. Ctrl-C (SIGINT), SIGTERM and SIGHUP become a cancel request that the
// long loops poll, so the run stops between steps and no output file is left half written.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "volmesh/core/reporter.hpp"

namespace volmesh {

// Installs handlers that turn SIGINT, SIGTERM and SIGHUP into interrupt_requested() == true (idempotent).
// A second SIGINT while the first is being honoured ends the process at once (exit 130).
void install_interrupt_handlers();
bool interrupt_requested() noexcept;

class ConsoleReporter : public Reporter {
 public:
  enum class Mode { Auto, Bar, Lines, Quiet };  // Auto: Bar on a terminal, else Lines
  explicit ConsoleReporter(Mode mode = Mode::Auto, std::FILE* out = stderr);
  ~ConsoleReporter() override;

  void log(LogLevel level, std::string_view message) override;
  void progress(std::string_view stage, double fraction, std::string_view detail = {}) override;
  bool cancel_requested() const override;

  // Ends a bar line in progress and prints the plain lines held back from the first second (call it when
  // the run succeeded, before printing its own output; a failed run's held lines are dropped).
  void finish();
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  void draw(double fraction, std::string_view detail, bool force);
  double seconds_since_start() const;

  Mode mode_;
  std::FILE* out_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_, stage_start_, last_draw_;
  bool bar_open_ = false;
  std::vector<std::string> pending_;
  std::vector<std::string> warnings_;
};

}  // namespace volmesh
