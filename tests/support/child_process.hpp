#pragma once
// A child process of a test (one of the project's executables), its output in a file, stopped on destruction.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace hjarl::testing {

class ChildProcess {
 public:
  // exe: a name in build/bin; stdout and stderr go to `log`.
  ChildProcess(const std::string& exe, const std::vector<std::string>& args, const std::string& log) {
    const std::string path = std::string(HJARL_BINARY_DIR) + "/bin/" + exe;
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int fd = open(log.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
      }
      std::vector<std::string> copy = args;
      std::vector<char*> argv{const_cast<char*>(path.c_str())};
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(path.c_str(), argv.data());
      _exit(127);
    }
  }
  ~ChildProcess() { kill_now(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  void kill_now() { signal_and_wait(SIGKILL); }
  // Waits up to `seconds` for the process to exit by itself; its exit code, or -1 (then it is killed).
  int wait_exit(double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 20) && pid_ > 0; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      usleep(50000);
    }
    kill_now();
    return -1;
  }
  bool running() const { return pid_ > 0; }

 private:
  void signal_and_wait(int sig) {
    if (pid_ <= 0) return;
    kill(pid_, sig);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  pid_t pid_ = -1;
};

}  // namespace hjarl::testing
