#include "pirfnav/port/v4l2_syscalls.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <new>

namespace pirfnav {
namespace {

class SystemSyscalls final : public V4l2Syscalls {
 public:
  int Open(const char* path, int flags) override {
    const int fd = ::open(path, flags);
    return fd >= 0 ? fd : -errno;
  }
  int Close(int fd) override { return ::close(fd) == 0 ? 0 : -errno; }
  int Ioctl(int fd, unsigned long request, void* arg) override {
    const int r = ::ioctl(fd, request, arg);
    return r >= 0 ? r : -errno;
  }
  int Mmap(int fd, std::size_t length, off_t offset, void** addr) override {
    void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd,
                     offset);
    if (p == MAP_FAILED) return -errno;
    *addr = p;
    return 0;
  }
  int Munmap(void* addr, std::size_t length) override {
    return ::munmap(addr, length) == 0 ? 0 : -errno;
  }
  int Poll(int fd, short events, int timeout_ms, short* revents) override {
    pollfd p = {fd, events, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0) return -errno;
    *revents = p.revents;
    return r;
  }
};

}  // namespace

V4l2Syscalls& SystemV4l2Syscalls() {
  // Placement into static storage: constructed once, on first use, and
  // deliberately never destroyed (see the header).
  alignas(SystemSyscalls) static unsigned char storage[sizeof(SystemSyscalls)];
  static SystemSyscalls* const instance = new (storage) SystemSyscalls();
  return *instance;
}

}  // namespace pirfnav
