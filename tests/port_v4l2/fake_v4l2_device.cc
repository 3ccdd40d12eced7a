#include "fake_v4l2_device.h"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

namespace pirfnav::testing {
namespace {

const char* ErrnoName(int err) {
  switch (err) {
    case EINTR: return "EINTR";
    case EAGAIN: return "EAGAIN";
    case EINVAL: return "EINVAL";
    case EBUSY: return "EBUSY";
    case ENODEV: return "ENODEV";
    case ENOENT: return "ENOENT";
    case EBADF: return "EBADF";
    case ENOTTY: return "ENOTTY";
    case EIO: return "EIO";
    case ENOMEM: return "ENOMEM";
    case EACCES: return "EACCES";
    default: return "E?";
  }
}

}  // namespace

std::string FourCcName(std::uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    s += static_cast<char>((fourcc >> (8 * i)) & 0xFF);
  }
  return s;
}

FakeV4l2Device::FakeV4l2Device()
    : formats{V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12,
              V4L2_PIX_FMT_YUV420, V4L2_PIX_FMT_MJPEG} {}

void FakeV4l2Device::FailNext(FakeOp op, int err, int times) {
  for (int i = 0; i < times; ++i) failures_.push_back({op, err, 0});
}

void FakeV4l2Device::FailAfter(FakeOp op, int successes, int err) {
  failures_.push_back({op, err, successes});
}

void FakeV4l2Device::Unplug() {
  present_ = false;
  lost_ = open_;
  if (logging) Log("[unplug]");
}

void FakeV4l2Device::Replug() {
  present_ = true;
  if (logging) Log("[replug]");
}

int FakeV4l2Device::mapped_count() const {
  int n = 0;
  for (const Buffer& b : buffers_) n += b.mapped ? 1 : 0;
  return n;
}

std::string FakeV4l2Device::LogFrom(std::size_t from) const {
  std::string out;
  for (std::size_t i = from; i < log.size(); ++i) {
    if (i > from) out += ", ";
    out += log[i];
  }
  return out;
}

void FakeV4l2Device::Log(std::string entry) {
  if (logging) log.push_back(std::move(entry));
}

int FakeV4l2Device::Scripted(FakeOp op, const char* what) {
  for (auto it = failures_.begin(); it != failures_.end(); ++it) {
    if (it->op == op) {
      if (it->skip > 0) {
        --it->skip;
        return 0;
      }
      const int err = it->err;
      failures_.erase(it);
      if (logging) Log(std::string(what) + " -> " + ErrnoName(err));
      return -err;
    }
  }
  return 0;
}

int FakeV4l2Device::CheckFd(int fd, const char* what) {
  if (!open_ || fd != fd_) {
    if (logging) Log(std::string(what) + " -> EBADF");
    return -EBADF;
  }
  if (lost_) {
    if (logging) Log(std::string(what) + " -> ENODEV");
    return -ENODEV;
  }
  return 0;
}

int FakeV4l2Device::Open(const char* p, int /*flags*/) {
  if (int r = Scripted(FakeOp::kOpen, "open")) return r;
  if (!present_ || std::strcmp(p, path) != 0) {
    Log("open -> ENOENT");
    return -ENOENT;
  }
  if (open_) {
    Log("open -> EBUSY");
    return -EBUSY;
  }
  Log("open");
  // A fresh device after (re)plug: nothing allocated, nothing streaming.
  open_ = true;
  lost_ = false;
  streaming_ = false;
  fd_ = next_fd_++;
  ++open_count_;
  return fd_;
}

int FakeV4l2Device::Close(int fd) {
  if (int r = Scripted(FakeOp::kClose, "close")) return r;
  if (!open_ || fd != fd_) {
    Log("close -> EBADF");
    return -EBADF;
  }
  Log("close");
  open_ = false;
  streaming_ = false;
  queued_.clear();
  done_.clear();
  // The last close frees the buffers, unless some are still mapped: then
  // the pages stay readable until the last munmap, as with a real driver.
  if (mapped_count() == 0) buffers_.clear();
  return 0;
}

int FakeV4l2Device::SetFormat(v4l2_format* f) {
  if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
  v4l2_pix_format& pix = f->fmt.pix;
  const std::string asked = FourCcName(pix.pixelformat) + " " +
                            std::to_string(pix.width) + "x" +
                            std::to_string(pix.height);
  if (streaming_ || !buffers_.empty()) {
    Log("S_FMT " + asked + " -> EBUSY");
    return -EBUSY;
  }
  std::uint32_t fourcc = pix.pixelformat;
  if (std::find(formats.begin(), formats.end(), fourcc) == formats.end()) {
    if (einval_for_unknown_format || formats.empty()) {
      Log("S_FMT " + asked + " -> EINVAL");
      return -EINVAL;
    }
    fourcc = formats[0];
  }
  std::uint32_t w = std::clamp<std::uint32_t>(pix.width, 16, max_width);
  std::uint32_t h = std::clamp<std::uint32_t>(pix.height, 16, max_height);
  w -= w % width_step;
  FakeFormat out;
  out.pixelformat = fourcc;
  out.width = w;
  out.height = h;
  const std::uint32_t half_rows = (h + 1) / 2;
  switch (fourcc) {
    case V4L2_PIX_FMT_GREY:
      out.bytesperline = w + line_padding;
      out.sizeimage = out.bytesperline * h;
      break;
    case V4L2_PIX_FMT_YUYV:
      out.bytesperline = 2 * w + line_padding;
      out.sizeimage = out.bytesperline * h;
      break;
    case V4L2_PIX_FMT_NV12:
      out.bytesperline = w + line_padding;
      out.sizeimage = out.bytesperline * (h + half_rows);
      break;
    case V4L2_PIX_FMT_YUV420:
      // Chroma stride is half the luma stride: keep the padding even.
      out.bytesperline = w + (line_padding & ~1u);
      out.sizeimage =
          out.bytesperline * h + 2 * (out.bytesperline / 2) * half_rows;
      break;
    default:  // compressed
      out.bytesperline = 0;
      out.sizeimage = mjpeg_sizeimage != 0 ? mjpeg_sizeimage : w * h;
      break;
  }
  format_ = out;
  pix.pixelformat = out.pixelformat;
  pix.width = out.width;
  pix.height = out.height;
  pix.bytesperline = out.bytesperline;
  pix.sizeimage = out.sizeimage;
  pix.field = field;
  pix.colorspace = V4L2_COLORSPACE_SRGB;
  Log("S_FMT " + asked);
  return 0;
}

int FakeV4l2Device::RequestBuffers(v4l2_requestbuffers* req) {
  const std::string what = "REQBUFS " + std::to_string(req->count);
  if (req->type != V4L2_BUF_TYPE_VIDEO_CAPTURE ||
      req->memory != V4L2_MEMORY_MMAP) {
    Log(what + " -> EINVAL");
    return -EINVAL;
  }
  if (streaming_ || mapped_count() > 0) {
    Log(what + " -> EBUSY");
    return -EBUSY;
  }
  buffers_.clear();
  queued_.clear();
  done_.clear();
  if (req->count > 0) {
    const std::uint32_t n = std::clamp(req->count, min_buffers, max_buffers);
    buffers_.resize(n);
    for (Buffer& b : buffers_) b.memory.assign(format_.sizeimage, 0);
    queued_.reserve(n);
    done_.reserve(n);
    req->count = n;
  }
  Log(what);
  return 0;
}

int FakeV4l2Device::Ioctl(int fd, unsigned long request, void* arg) {
  switch (request) {
    case VIDIOC_QUERYCAP: {
      if (int r = Scripted(FakeOp::kQueryCap, "QUERYCAP")) return r;
      if (int r = CheckFd(fd, "QUERYCAP")) return r;
      auto* cap = static_cast<v4l2_capability*>(arg);
      std::memset(cap, 0, sizeof(*cap));
      std::strcpy(reinterpret_cast<char*>(cap->driver), "fake");
      std::strcpy(reinterpret_cast<char*>(cap->card), "pirfnav fake camera");
      cap->capabilities = capabilities | V4L2_CAP_DEVICE_CAPS;
      cap->device_caps = capabilities;
      Log("QUERYCAP");
      return 0;
    }
    case VIDIOC_S_FMT: {
      if (int r = Scripted(FakeOp::kSFmt, "S_FMT")) return r;
      if (int r = CheckFd(fd, "S_FMT")) return r;
      return SetFormat(static_cast<v4l2_format*>(arg));
    }
    case VIDIOC_REQBUFS: {
      if (int r = Scripted(FakeOp::kReqBufs, "REQBUFS")) return r;
      if (int r = CheckFd(fd, "REQBUFS")) return r;
      return RequestBuffers(static_cast<v4l2_requestbuffers*>(arg));
    }
    case VIDIOC_QUERYBUF: {
      if (int r = Scripted(FakeOp::kQueryBuf, "QUERYBUF")) return r;
      if (int r = CheckFd(fd, "QUERYBUF")) return r;
      auto* buf = static_cast<v4l2_buffer*>(arg);
      if (buf->index >= buffers_.size()) {
        Log("QUERYBUF " + std::to_string(buf->index) + " -> EINVAL");
        return -EINVAL;
      }
      buf->length = static_cast<std::uint32_t>(buffers_[buf->index].memory.size());
      buf->m.offset = static_cast<std::uint32_t>(buf->index * kOffsetStep);
      buf->flags = V4L2_BUF_FLAG_MAPPED;
      Log("QUERYBUF " + std::to_string(buf->index));
      return 0;
    }
    case VIDIOC_QBUF: {
      if (int r = Scripted(FakeOp::kQBuf, "QBUF")) return r;
      if (int r = CheckFd(fd, "QBUF")) return r;
      auto* buf = static_cast<v4l2_buffer*>(arg);
      if (buf->index >= buffers_.size() ||
          buffers_[buf->index].owner != Owner::kUser) {
        Log("QBUF " + std::to_string(buf->index) + " -> EINVAL");
        return -EINVAL;
      }
      buffers_[buf->index].owner = Owner::kQueued;
      queued_.push_back(static_cast<int>(buf->index));
      if (logging) Log("QBUF " + std::to_string(buf->index));
      return 0;
    }
    case VIDIOC_DQBUF: {
      if (int r = Scripted(FakeOp::kDQBuf, "DQBUF")) return r;
      if (int r = CheckFd(fd, "DQBUF")) return r;
      if (!streaming_) {
        Log("DQBUF -> EINVAL");
        return -EINVAL;
      }
      if (done_.empty()) {
        Log("DQBUF -> EAGAIN");
        return -EAGAIN;
      }
      const int i = done_.front();
      done_.erase(done_.begin());
      Buffer& b = buffers_[i];
      b.owner = Owner::kUser;
      auto* buf = static_cast<v4l2_buffer*>(arg);
      buf->index = static_cast<std::uint32_t>(i);
      buf->bytesused = b.bytesused;
      buf->flags = b.flags | V4L2_BUF_FLAG_MAPPED;
      buf->sequence = b.sequence;
      buf->length = static_cast<std::uint32_t>(b.memory.size());
      buf->m.offset = static_cast<std::uint32_t>(i * kOffsetStep);
      if (logging) Log("DQBUF " + std::to_string(i));
      return 0;
    }
    case VIDIOC_STREAMON: {
      if (int r = Scripted(FakeOp::kStreamOn, "STREAMON")) return r;
      if (int r = CheckFd(fd, "STREAMON")) return r;
      if (buffers_.empty()) {
        Log("STREAMON -> EINVAL");
        return -EINVAL;
      }
      streaming_ = true;
      sequence_ = 0;
      Log("STREAMON");
      return 0;
    }
    case VIDIOC_STREAMOFF: {
      if (int r = Scripted(FakeOp::kStreamOff, "STREAMOFF")) return r;
      if (int r = CheckFd(fd, "STREAMOFF")) return r;
      // As in vb2: every buffer returns to the user, filled or not.
      streaming_ = false;
      queued_.clear();
      done_.clear();
      for (Buffer& b : buffers_) b.owner = Owner::kUser;
      Log("STREAMOFF");
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      const bool set = request == VIDIOC_S_PARM;
      const char* what = set ? "S_PARM" : "G_PARM";
      if (int r = Scripted(FakeOp::kParm, what)) return r;
      if (int r = CheckFd(fd, what)) return r;
      if (!has_frame_rate) {
        Log(std::string(what) + " -> ENOTTY");
        return -ENOTTY;
      }
      auto* parm = static_cast<v4l2_streamparm*>(arg);
      if (parm->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
      v4l2_fract& t = parm->parm.capture.timeperframe;
      std::string entry = what;
      if (set) {
        // Appended piece by piece: GCC 12's -Wrestrict misfires on
        // " " + std::to_string(...) here.
        entry += ' ';
        entry += std::to_string(t.numerator);
        entry += '/';
        entry += std::to_string(t.denominator);
        if (t.numerator != 0 && t.denominator != 0) {
          fps = std::clamp<std::uint32_t>(t.denominator / t.numerator, 1,
                                          max_fps);
        }
      }
      std::memset(&parm->parm, 0, sizeof(parm->parm));
      parm->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      t.numerator = 1;
      t.denominator = fps;
      Log(entry);
      return 0;
    }
    default:
      Log("ioctl ? -> ENOTTY");
      return -ENOTTY;
  }
}

int FakeV4l2Device::Mmap(int fd, std::size_t length, off_t offset,
                         void** addr) {
  if (int r = Scripted(FakeOp::kMmap, "mmap")) return r;
  if (int r = CheckFd(fd, "mmap")) return r;
  const off_t index = offset / kOffsetStep;
  if (offset % kOffsetStep != 0 || index < 0 ||
      index >= static_cast<off_t>(buffers_.size()) ||
      length != buffers_[static_cast<std::size_t>(index)].memory.size()) {
    Log("mmap -> EINVAL");
    return -EINVAL;
  }
  Buffer& b = buffers_[static_cast<std::size_t>(index)];
  b.mapped = true;
  *addr = b.memory.data();
  Log("mmap " + std::to_string(index));
  return 0;
}

int FakeV4l2Device::Munmap(void* addr, std::size_t length) {
  if (int r = Scripted(FakeOp::kMunmap, "munmap")) return r;
  for (std::size_t i = 0; i < buffers_.size(); ++i) {
    Buffer& b = buffers_[i];
    if (b.mapped && b.memory.data() == addr && b.memory.size() == length) {
      b.mapped = false;
      Log("munmap " + std::to_string(i));
      if (!open_ && mapped_count() == 0) buffers_.clear();
      return 0;
    }
  }
  Log("munmap -> EINVAL");
  return -EINVAL;
}

bool FakeV4l2Device::Fill() {
  if (queued_.empty()) return false;
  if (frames.empty() && generator_ == nullptr) return false;
  const int i = queued_.front();
  queued_.erase(queued_.begin());
  Buffer& b = buffers_[i];
  if (!frames.empty()) {
    FakeFrame& f = frames.front();
    const std::size_t n = std::min(f.bytes.size(), b.memory.size());
    std::copy_n(f.bytes.begin(), n, b.memory.begin());
    b.bytesused = f.bytesused >= 0 ? static_cast<std::uint32_t>(f.bytesused)
                                   : static_cast<std::uint32_t>(n);
    b.flags = f.flags;
    sequence_ += f.dropped_before;
    frames.pop_front();
  } else {
    b.bytesused = generator_(generator_context_, b.memory.data(),
                             b.memory.size(), sequence_);
    b.flags = 0;
  }
  b.sequence = sequence_++;
  b.owner = Owner::kDone;
  done_.push_back(i);
  return true;
}

int FakeV4l2Device::Poll(int fd, short events, int /*timeout_ms*/,
                         short* revents) {
  if (int r = Scripted(FakeOp::kPoll, "poll")) return r;
  if (!open_ || fd != fd_) {
    *revents = POLLNVAL;
    Log("poll -> POLLNVAL");
    return 1;
  }
  if (lost_) {
    // What v4l2_poll() answers for an unregistered (unplugged) device.
    *revents = POLLERR | POLLHUP;
    Log("poll -> POLLERR|POLLHUP");
    return 1;
  }
  if (!streaming_) {
    *revents = POLLERR;
    Log("poll -> POLLERR");
    return 1;
  }
  if (done_.empty() && !Fill()) {
    *revents = 0;
    Log("poll -> timeout");
    return 0;
  }
  *revents = static_cast<short>(events & (POLLIN | POLLRDNORM));
  if (logging) Log("poll");
  return 1;
}

std::vector<std::uint8_t> MakeRawFrame(const FakeFormat& f,
                                       std::uint32_t seed) {
  std::vector<std::uint8_t> out(f.sizeimage, 0xEE);
  const int w = static_cast<int>(f.width);
  const int h = static_cast<int>(f.height);
  const std::size_t line = f.bytesperline;
  switch (f.pixelformat) {
    case V4L2_PIX_FMT_GREY:
    case V4L2_PIX_FMT_NV12:
    case V4L2_PIX_FMT_YUV420:
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) out[y * line + x] = PatternY(x, y, seed);
      }
      break;
    case V4L2_PIX_FMT_YUYV:
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          out[y * line + 2 * x] = PatternY(x, y, seed);
          out[y * line + 2 * x + 1] = (x % 2 == 0) ? 0x55 : 0xAA;
        }
      }
      break;
    default:
      break;
  }
  const std::size_t y_end = line * f.height;
  const std::size_t half_rows = (f.height + 1) / 2;
  if (f.pixelformat == V4L2_PIX_FMT_NV12) {
    for (std::size_t r = 0; r < half_rows; ++r) {
      for (int x = 0; x + 1 < w + 1; x += 2) {
        out[y_end + r * line + x] = 0x55;
        if (x + 1 < w) out[y_end + r * line + x + 1] = 0xAA;
      }
    }
  } else if (f.pixelformat == V4L2_PIX_FMT_YUV420) {
    const std::size_t cline = line / 2;
    const std::size_t v_start = y_end + cline * half_rows;
    for (std::size_t r = 0; r < half_rows; ++r) {
      for (int x = 0; x < (w + 1) / 2; ++x) {
        out[y_end + r * cline + x] = 0x55;
        out[v_start + r * cline + x] = 0xAA;
      }
    }
  }
  return out;
}

}  // namespace pirfnav::testing
