#include "volmesh/pipeline/console.hpp"

#include <signal.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>

namespace volmesh {

namespace {

volatile std::sig_atomic_t interrupted = 0;

extern "C" void on_interrupt(int signal_number) {
  // The first signal asks the run to stop at its next check; a second Ctrl-C means "now". Temporaries
  // left then are named .tmp-*, never like a finished output.
  if (interrupted && signal_number == SIGINT) _exit(130);
  interrupted = 1;
}

int terminal_columns(std::FILE* out) {
  winsize size{};
  if (ioctl(fileno(out), TIOCGWINSZ, &size) == 0 && size.ws_col >= 20) return size.ws_col;
  return 80;
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  // A closed terminal or ssh session: by default SIGHUP ended the run at once, its temporaries left.
  sigaction(SIGHUP, &action, nullptr);
}

bool interrupt_requested() noexcept { return interrupted != 0; }

ConsoleReporter::ConsoleReporter(Mode mode, std::FILE* out)
    : mode_(mode == Mode::Auto ? (isatty(fileno(out)) ? Mode::Bar : Mode::Lines) : mode), out_(out),
      start_(std::chrono::steady_clock::now()), stage_start_(start_), last_draw_(start_) {}

// Lines held back from the first second are dropped: the run failed (finish() was not called), and its
// error line is then all that stderr shows.
ConsoleReporter::~ConsoleReporter() {
  if (bar_open_) std::fputc('\n', out_);
  std::fflush(out_);
}

double ConsoleReporter::seconds_since_start() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ConsoleReporter::finish() {
  if (bar_open_) std::fputc('\n', out_);
  bar_open_ = false;
  for (const std::string& line : pending_) std::fputs(line.c_str(), out_);
  pending_.clear();
  std::fflush(out_);
}

void ConsoleReporter::log(LogLevel level, std::string_view message) {
  if (level == LogLevel::Warning) warnings_.emplace_back(message);
  if (mode_ == Mode::Quiet || level == LogLevel::Debug) return;
  finish();  // held progress lines first, in order
  std::fprintf(out_, "volmesh: %s%.*s\n", level == LogLevel::Warning ? "warning: " : "", static_cast<int>(message.size()), message.data());
  std::fflush(out_);
}

bool ConsoleReporter::cancel_requested() const { return interrupt_requested(); }

void ConsoleReporter::progress(std::string_view stage, double fraction, std::string_view detail) {
  if (mode_ == Mode::Quiet) return;
  const bool new_stage = stage != stage_;
  if (new_stage) {
    if (bar_open_) std::fputc('\n', out_);
    bar_open_ = false;
    stage_ = stage;
    stage_start_ = std::chrono::steady_clock::now();
  }
  draw(std::clamp(fraction, 0.0, 1.0), detail, new_stage || fraction >= 1);
}

void ConsoleReporter::draw(double fraction, std::string_view detail, bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  const double stage_s = std::chrono::duration<double>(now - stage_start_).count();
  char head[160];
  if (mode_ == Mode::Bar) {
    // Redrawn at most 10 times a second: the refiner reports every 1024 steps, far more often.
    if (!force && since_draw < 0.1) return;
    // The bar gives way (24 characters down to 10) to a detail that would not fit the line (batch's counts).
    const std::size_t columns = static_cast<std::size_t>(terminal_columns(out_) - 1);
    const auto head_with = [&](const std::string& bar) {
      std::snprintf(head, sizeof head, "%-7s [%s] %3d%% %7.1f s  ", stage_.c_str(), bar.c_str(), static_cast<int>(fraction * 100), stage_s);
      return std::string(head);
    };
    const std::size_t around_bar = head_with("").size() + detail.size();
    const int width = static_cast<int>(std::clamp<std::size_t>(columns - std::min(columns, around_bar), 10, 24));
    const int filled = static_cast<int>(fraction * width + 0.5);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(width - filled), '.');
    std::string line = head_with(bar);
    line.append(detail);
    if (line.size() > columns) line.resize(columns);
    std::fprintf(out_, "\r%s\x1b[K", line.c_str());
    bar_open_ = true;
  } else {
    // Plain lines: a stage's end, and every 10 s of a long stage, so a log stays short (and a run that
    // fails at once prints its one error line only).
    if (fraction < 1 && since_draw < 10) return;
    std::snprintf(head, sizeof head, "volmesh: [%7.1f s] %s %3d%%", seconds_since_start(), stage_.c_str(), static_cast<int>(fraction * 100));
    std::string line = head;
    if (!detail.empty()) line.append(": ").append(detail);
    line += '\n';
    // The first second's lines wait for finish(): a run that fails at once shows its error line only.
    if (seconds_since_start() < 1) {
      pending_.push_back(line);
      last_draw_ = now;
      return;
    }
    for (const std::string& held : pending_) std::fputs(held.c_str(), out_);
    pending_.clear();
    std::fputs(line.c_str(), out_);
  }
  std::fflush(out_);
  last_draw_ = now;
}

}  // namespace volmesh
