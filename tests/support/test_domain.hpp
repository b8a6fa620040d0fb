#pragma once
// A DDS domain id that no other test process on this machine holds: ctest runs suites side by side, and two
// services with the same names on one domain would answer each other's clients. The id is claimed with an
// flock on /tmp/hjarl-test-domain-<id>.lock for the life of the process (the kernel releases it at exit).
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

namespace hjarl::testing {

// Each call claims another domain.
inline int claim_test_domain() {
  {
    // Domains 100..229, starting at a pid-dependent id.
    for (int k = 0; k < 130; ++k) {
      const int id = 100 + (static_cast<int>(getpid()) + k) % 130;
      const std::string path = "/tmp/hjarl-test-domain-" + std::to_string(id) + ".lock";
      const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
      if (fd < 0) continue;
      if (flock(fd, LOCK_EX | LOCK_NB) == 0) return id;  // fd stays open: the lock lives as long as we do
      close(fd);
    }
    throw std::runtime_error("no free DDS test domain in 100..229");
  }
}

// The domain of this test process (claimed on first use).
inline int exclusive_test_domain() {
  static const int domain = claim_test_domain();
  return domain;
}

}  // namespace hjarl::testing
