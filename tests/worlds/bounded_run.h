// For tests of cases that broken code hangs on or exhausts memory with (a quadratic check, an
// octree of billions of voxels): the case runs in a child process under a wall-clock limit and
// an address-space limit, so that it fails the test quickly instead of stalling the machine.
#pragma once

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <exception>
#include <functional>
#include <string>

namespace fsd::test {

struct BoundedRun {
  bool finished = false;  // the job returned (or threw) within the limits
  std::string output;     // what it returned, or "exception: WHAT"
  std::string how;        // why it did not finish
};

// `job` runs in a forked child: its result comes back through a pipe, Catch's assertions do not
// (check the result in the parent). A job that goes over `seconds` is killed; allocations past
// `memory_bytes` of address space fail with std::bad_alloc.
inline BoundedRun runBounded(const std::function<std::string()>& job, unsigned seconds = 30,
                             std::size_t memory_bytes = std::size_t(3) << 30) {
  BoundedRun r;
  int fds[2];
  if (pipe(fds) != 0) {
    r.how = "pipe failed";
    return r;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    r.how = "fork failed";
    return r;
  }
  if (pid == 0) {
    close(fds[0]);
    const rlimit limit{memory_bytes, memory_bytes};
    setrlimit(RLIMIT_AS, &limit);
    alarm(seconds);
    std::string out;
    try {
      out = job();
    } catch (const std::exception& e) {
      out = std::string("exception: ") + e.what();
    }
    for (std::size_t done = 0; done < out.size();) {
      const ssize_t n = write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    _exit(0);  // no atexit handlers: Catch's belong to the parent
  }
  close(fds[1]);
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) r.output.append(buf, buf + n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.finished = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (WIFSIGNALED(status)) {
    r.how = WTERMSIG(status) == SIGALRM ? "over the time limit of " + std::to_string(seconds) + " s"
                                        : "killed by signal " + std::to_string(WTERMSIG(status));
  }
  return r;
}

}  // namespace fsd::test
