#include "child_process.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>

#include "volmesh/core/error.hpp"

namespace volmesh::detail {

bool write_exact(int fd, const void* data, std::size_t size) {
  const char* bytes = static_cast<const char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, bytes + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool read_exact(int fd, void* data, std::size_t size) {
  char* bytes = static_cast<char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::read(fd, bytes + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

namespace {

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

ChildOutcome run_in_child(const std::function<void(int fd)>& work, const std::function<bool(int fd)>& receive) {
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
    // Without a file for it, the child's stderr goes nowhere: library noise never reaches the terminal.
    const int err_fd = errors ? ::fileno(errors) : ::open("/dev/null", O_WRONLY);
    if (err_fd >= 0) ::dup2(err_fd, STDERR_FILENO);
    int status = 0;
    try {
      work(fds[1]);
    } catch (...) {
      status = 70;
    }
    ::close(fds[1]);
    // _exit: no atexit handlers, no static destructors of libraries, no buffered output of the parent's.
    ::_exit(status);
  }
  ::close(fds[1]);
  ChildOutcome outcome;
  bool received = false;
  std::exception_ptr failure;  // what receive() threw (out of memory), passed on once the child is reaped
  try {
    received = receive(fds[0]);
  } catch (...) {
    failure = std::current_exception();
  }
  // Closed before waiting: a child still writing then stops (EPIPE) instead of blocking for good.
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  outcome.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  outcome.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
  outcome.completed = WIFEXITED(status) && WEXITSTATUS(status) == 0 && received;
  if (failure) {
    if (errors) std::fclose(errors);
    std::rethrow_exception(failure);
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
