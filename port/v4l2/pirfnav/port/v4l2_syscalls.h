// The one seam between the V4L2 backend and the kernel.
//
// Every system call the backend makes (open, close, ioctl, mmap, munmap,
// poll) goes through a V4l2Syscalls it holds a pointer to. The default,
// SystemV4l2Syscalls(), calls the real ones; tests hand in a scripted fake
// device, so capture, format negotiation, errors and unplugging are all
// tested on a host without a camera.
//
// Calls return a result >= 0 or -errno, never -1 with errno set: a fake
// then does not have to touch the global errno, and the caller cannot read
// a stale one.
#pragma once

#include <sys/types.h>

#include <cstddef>

namespace pirfnav {

class V4l2Syscalls {
 public:
  virtual ~V4l2Syscalls() = default;

  // open(2); the new descriptor or -errno.
  virtual int Open(const char* path, int flags) = 0;
  // close(2); 0 or -errno.
  virtual int Close(int fd) = 0;
  // ioctl(2) with a pointer argument (every V4L2 request takes one);
  // 0 (or the ioctl's result) or -errno.
  virtual int Ioctl(int fd, unsigned long request, void* arg) = 0;
  // mmap(2) of `length` bytes at `offset`, read/write and shared (the only
  // mapping V4L2 streaming uses); 0 and *addr set, or -errno.
  virtual int Mmap(int fd, std::size_t length, off_t offset, void** addr) = 0;
  // munmap(2); 0 or -errno.
  virtual int Munmap(void* addr, std::size_t length) = 0;
  // poll(2) on one descriptor; > 0 with *revents set, 0 on timeout, or
  // -errno.
  virtual int Poll(int fd, short events, int timeout_ms, short* revents) = 0;
};

// The real system calls. Never destroyed, so a V4l2Source that is itself a
// static object can still close its device during exit.
V4l2Syscalls& SystemV4l2Syscalls();

}  // namespace pirfnav
