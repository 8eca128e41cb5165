#pragma once
// Runs this process out of file descriptors, as a daemon under load would be: the soft
// RLIMIT_NOFILE is lowered to what is open now plus a few, and the rest are taken by
// duplicates of /dev/null; release() hands some back, the destructor all, and restores the
// limit. For tests of what a server does when accept() fails with EMFILE.

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace echoslice::testing {

// UndefinedBehaviorSanitizer's vptr check tests whether memory is readable by writing it to a
// pipe: with no descriptor left it cannot, and reports a valid object as one with an invalid
// vptr. Under AddressSanitizer + UBSan these tests are skipped (the plain and ThreadSanitizer
// builds run them).
#if defined(__SANITIZE_ADDRESS__)
#define ECHOSLICE_SKIP_WITHOUT_SPARE_DESCRIPTORS()                                         \
  GTEST_SKIP() << "UBSan's vptr check needs descriptors of its own (a pipe), which this test " \
                  "takes away"
#else
#define ECHOSLICE_SKIP_WITHOUT_SPARE_DESCRIPTORS() static_cast<void>(0)
#endif

class DescriptorExhaustion {
 public:
  DescriptorExhaustion() {
    if (::getrlimit(RLIMIT_NOFILE, &saved_) != 0) throw std::runtime_error("getrlimit failed");
    std::size_t open = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/fd"))
      ++open;
    rlimit lowered = saved_;
    lowered.rlim_cur = open + 16;
    if (::setrlimit(RLIMIT_NOFILE, &lowered) != 0) throw std::runtime_error("setrlimit failed");
    null_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null_ < 0) throw std::runtime_error("cannot open /dev/null");
    for (;;) {
      const int fd = ::fcntl(null_, F_DUPFD_CLOEXEC, 0);
      if (fd < 0) {
        if (errno != EMFILE) throw std::runtime_error("dup failed other than with EMFILE");
        break;
      }
      taken_.push_back(fd);
    }
  }
  ~DescriptorExhaustion() {
    release(taken_.size());
    ::close(null_);
    ::setrlimit(RLIMIT_NOFILE, &saved_);
  }
  DescriptorExhaustion(const DescriptorExhaustion&) = delete;
  DescriptorExhaustion& operator=(const DescriptorExhaustion&) = delete;

  // Frees `count` descriptors (the next socket or file this process opens takes one).
  void release(std::size_t count) {
    for (std::size_t i = 0; i < count && !taken_.empty(); ++i) {
      ::close(taken_.back());
      taken_.pop_back();
    }
  }

 private:
  rlimit saved_{};
  int null_ = -1;
  std::vector<int> taken_;
};

// What a server waiting out exhausted descriptors may take of a core, pausing between
// accepts; spinning takes all of one. The sanitizers' runtimes wake threads of their own.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr double kPausedAcceptCpuShare = 0.25;
#else
inline constexpr double kPausedAcceptCpuShare = 0.10;
#endif

// CPU seconds this process used, user and system, all threads.
inline double process_cpu_seconds() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

}  // namespace echoslice::testing
