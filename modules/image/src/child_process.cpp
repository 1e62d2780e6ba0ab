#include "child_process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace {

bool write_all(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string read_all(int fd) {
  std::string bytes;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  return bytes;
}

// The last 4 KB of the child's stderr file.
std::string file_end(std::FILE* file) {
  std::fflush(file);
  std::fseek(file, 0, SEEK_END);
  const long size = std::ftell(file);
  const long from = size > 4096 ? size - 4096 : 0;
  std::fseek(file, from, SEEK_SET);
  std::string text(static_cast<std::size_t>(size - from), '\0');
  text.resize(std::fread(text.data(), 1, text.size(), file));
  return text;
}

}  // namespace

ChildOutcome run_in_child(const std::function<std::string()>& work) {
  int fds[2];
  if (::pipe(fds) != 0) throw Error(ErrorCode::Internal, std::string("cannot create a pipe: ") + std::strerror(errno));
  // The child's stderr goes to a file (a pipe could fill up and stall a talkative child), read after.
  std::FILE* errors = std::tmpfile();
  std::fflush(nullptr);  // nothing buffered before the fork is written twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    if (errors) std::fclose(errors);
    throw Error(ErrorCode::Internal, std::string("cannot start a child process: ") + std::strerror(e));
  }
  if (pid == 0) {
    // An abort must end the child, not run a handler of the caller's (libFuzzer's, in the fuzz targets,
    // wrote the child's input out as a crash of its own). Cancel signals keep the caller's handlers.
    std::signal(SIGABRT, SIG_DFL);
    ::close(fds[0]);
    if (errors) ::dup2(::fileno(errors), STDERR_FILENO);
    int status = 0;
    try {
      if (!write_all(fds[1], work())) status = 74;
    } catch (...) {
      status = 70;
    }
    ::close(fds[1]);
    // _exit: no atexit handlers, no static destructors of libraries, no buffered output of the parent's.
    ::_exit(status);
  }
  ::close(fds[1]);
  ChildOutcome outcome;
  outcome.output = read_all(fds[0]);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    outcome.completed = true;
  } else {
    outcome.output.clear();
    outcome.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    outcome.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
  }
  if (errors) {
    if (!outcome.completed) outcome.stderr_end = file_end(errors);
    std::fclose(errors);
  }
  return outcome;
}

std::string failure_message(const std::string& stderr_end) {
  std::string message;
  const std::size_t assertion = stderr_end.rfind("Assertion `");
  const std::size_t summary = stderr_end.rfind("SUMMARY: ");
  if (assertion != std::string::npos) {
    message = stderr_end.substr(assertion + 11);
    const std::size_t end = message.find("' failed");
    message = "assertion " + message.substr(0, end) + " failed";
  } else if (summary != std::string::npos) {
    message = stderr_end.substr(summary + 9);
    message = message.substr(0, message.find('\n'));
  } else {
    message = stderr_end;
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) message.pop_back();
    const std::size_t start = message.find_last_of('\n');
    if (start != std::string::npos) message = message.substr(start + 1);
  }
  return printable_excerpt(message, 160);
}

bool stopped_by_sanitizer(const std::string& stderr_end) {
  return stderr_end.find("ERROR: AddressSanitizer") != std::string::npos || stderr_end.find("ERROR: LeakSanitizer") != std::string::npos ||
         stderr_end.find("SUMMARY: UndefinedBehaviorSanitizer") != std::string::npos || stderr_end.find("runtime error: ") != std::string::npos;
}

}  // namespace volmesh::detail
