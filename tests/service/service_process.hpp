#pragma once
// Runs `hjarl-solver serve` as a child process for the integration tests and waits for its ready line.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace hjarl::testing {

class ServiceProcess {
 public:
  ServiceProcess(const std::vector<std::string>& args, std::chrono::seconds ready_timeout = std::chrono::seconds(60)) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> argv;
      std::string exe = std::string(HJARL_BINARY_DIR) + "/bin/hjarl-solver";
      argv.push_back(exe.data());
      std::vector<std::string> copy = args;
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    stdout_ = out[0];
    // The service prints one JSON line once it serves.
    const auto deadline = std::chrono::steady_clock::now() + ready_timeout;
    while (ready_line_.find('\n') == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      pollfd p{stdout_, POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        kill_now();
        throw std::runtime_error("hjarl-solver serve did not become ready");
      }
      char buf[512];
      const auto n = read(stdout_, buf, sizeof buf);
      if (n <= 0) {
        kill_now();
        throw std::runtime_error("hjarl-solver serve exited before it was ready");
      }
      ready_line_.append(buf, static_cast<std::size_t>(n));
    }
  }
  ~ServiceProcess() { stop(SIGTERM); }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  const std::string& ready_line() const { return ready_line_; }
  void kill_now() { stop(SIGKILL); }
  // Returns the exit status (as waitpid gives it), or -1 when already stopped.
  int stop(int signal_number) {
    if (pid_ <= 0) return -1;
    kill(pid_, signal_number);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    close(stdout_);
    return status;
  }

 private:
  pid_t pid_ = -1;
  int stdout_ = -1;
  std::string ready_line_;
};

}  // namespace hjarl::testing
