#pragma once
// Runs a measurement in a child process, so that its peak resident memory (getrusage of the
// child) is its own, and hands the result back through a pipe. The result type must be trivially
// copyable (fixed-size text fields, no pointers).
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <type_traits>

namespace gim::bench {

// Fills `row` in a child by calling measure(row); returns "" or why no result came back.
template <class R, class F>
std::string runIsolated(R& row, F&& measure) {
  static_assert(std::is_trivially_copyable_v<R>, "the row crosses a pipe as bytes");
  int fd[2];
  if (pipe(fd) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid < 0) {
    close(fd[0]);
    close(fd[1]);
    return "fork failed";
  }
  if (pid == 0) {
    close(fd[0]);
    R r = row;
    measure(r);
    const char* p = reinterpret_cast<const char*>(&r);
    size_t left = sizeof r;
    while (left > 0) {
      const ssize_t w = write(fd[1], p, left);
      if (w <= 0) break;
      p += w;
      left -= size_t(w);
    }
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  R got{};
  char* p = reinterpret_cast<char*>(&got);
  size_t n = 0;
  while (n < sizeof got) {
    const ssize_t r = read(fd[0], p + n, sizeof got - n);
    if (r <= 0) break;
    n += size_t(r);
  }
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (n != sizeof got) return "child died (status " + std::to_string(status) + ")";
  row = got;
  return "";
}

}  // namespace gim::bench
