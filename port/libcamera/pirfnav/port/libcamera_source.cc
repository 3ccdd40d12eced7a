// libcamera backend (see libcamera_source.h). Built with -fno-exceptions
// and -fno-rtti: libcamera 0.0.3's public headers need neither.
#include "pirfnav/port/libcamera_source.h"

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include "pirfnav/port/latest_frame_handoff.h"

namespace pirfnav {
namespace {

libcamera::PixelFormat ToPixelFormat(LibcameraGrayFormat f) {
  switch (f) {
    case LibcameraGrayFormat::kYuv420: return libcamera::formats::YUV420;
    case LibcameraGrayFormat::kNv12: return libcamera::formats::NV12;
    case LibcameraGrayFormat::kNv21: return libcamera::formats::NV21;
    case LibcameraGrayFormat::kYvu420: return libcamera::formats::YVU420;
    case LibcameraGrayFormat::kR8: return libcamera::formats::R8;
    case LibcameraGrayFormat::kRgb888: return libcamera::formats::RGB888;
    case LibcameraGrayFormat::kBgr888: return libcamera::formats::BGR888;
  }
  return libcamera::formats::YUV420;
}

Status Errno(StatusCode code, const char* what, int ret) {
  return Status::Error(code, "libcamera: %s failed (%s)", what,
                       std::strerror(ret < 0 ? -ret : ret));
}

}  // namespace

struct LibcameraSource::Impl {
  struct Slot {
    libcamera::Request* request = nullptr;  // owned by requests[]
    const libcamera::FrameBuffer* buffer = nullptr;
    void* map = MAP_FAILED;
    std::size_t map_length = 0;
    const std::uint8_t* plane = nullptr;  // first plane: Y, or packed RGB
    int index = -1;  // frame index, written by the callback before publishing
  };

  ~Impl() {
    Teardown();
    if (manager_started) manager->stop();
    manager.reset();
  }

  void OnRequestCompleted(libcamera::Request* request);
  void OnDisconnected() {
    lost.store(true, std::memory_order_release);
    handoff.Wake();
  }
  void Requeue(int slot);
  Status Configure();
  Status StartStreaming();
  // Camera stopped, buffers and requests freed; still acquired and
  // configured.
  void StopStreaming();
  // Everything back to "manager running, no camera".
  void Teardown();

  std::unique_ptr<libcamera::CameraManager> manager;
  bool manager_started = false;
  std::shared_ptr<libcamera::Camera> camera;
  bool acquired = false;
  bool started = false;  // camera->start() succeeded
  std::unique_ptr<libcamera::CameraConfiguration> config;
  libcamera::Stream* stream = nullptr;
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator;
  std::unique_ptr<libcamera::Request> requests[kMaxBuffers];
  Slot slots[kMaxBuffers];
  int buffer_count = 0;
  std::size_t buffer_bytes = 0;
  // Packed RGB only: the luma image Next() converts each frame into.
  std::unique_ptr<std::uint8_t[]> luma;
  std::size_t luma_bytes = 0;

  LibcameraSourceOptions options;
  LibcameraGrayFormat format = LibcameraGrayFormat::kYuv420;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;
  // Bytes of the first plane a frame needs: stride * (height - 1) + the
  // last row's pixels.
  std::size_t plane_bytes = 0;
  char id[LibcameraCameraSelector::kMaxId] = {};
  mutable std::string id_scratch;  // camera_id_at()

  LatestFrameHandoff handoff;
  std::atomic<bool> lost{false};
  std::atomic<bool> stopping{false};
  std::atomic<bool> streaming{false};
  std::atomic<std::uint64_t> completed{0};
  std::atomic<std::uint64_t> dropped_before{0};  // drops of earlier Start()s
  int next_index = 0;  // callback thread only (between Start and Stop)
};

// libcamera's thread. Allocation-free on our side: slot bookkeeping only.
void LibcameraSource::Impl::OnRequestCompleted(libcamera::Request* request) {
  if (request->status() == libcamera::Request::RequestCancelled ||
      stopping.load(std::memory_order_acquire)) {
    return;  // Stop() frees it; nothing is requeued while stopping
  }
  const int slot = static_cast<int>(request->cookie());
  if (slot < 0 || slot >= buffer_count) return;  // not ours: cannot happen
  slots[slot].index = next_index++;
  completed.fetch_add(1, std::memory_order_relaxed);
  const int back = handoff.Publish(slot);
  if (back != LatestFrameHandoff::kNone) Requeue(back);
}

void LibcameraSource::Impl::Requeue(int slot) {
  libcamera::Request* r = slots[slot].request;
  r->reuse(libcamera::Request::ReuseBuffers);
  // Fails only once the camera is stopping or gone; the request then simply
  // stays with us until Stop() frees it.
  (void)camera->queueRequest(r);
}

LibcameraSource::LibcameraSource() : impl_(new (std::nothrow) Impl) {}
LibcameraSource::~LibcameraSource() = default;

Status LibcameraSource::StartManager() {
  if (impl_ == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted, "libcamera: out of memory");
  }
  Impl& m = *impl_;
  if (m.manager_started) return Status::Ok();
  if (m.manager == nullptr) {
    // libcamera aborts on a second CameraManager in one process; it keeps
    // the current one in a private static, so the best we can do is say so.
    m.manager.reset(new (std::nothrow) libcamera::CameraManager());
    if (m.manager == nullptr) {
      return Status::Error(StatusCode::kResourceExhausted, "libcamera: out of memory");
    }
  }
  const int ret = m.manager->start();
  if (ret < 0) return Errno(StatusCode::kUnavailable, "CameraManager::start", ret);
  m.manager_started = true;
  return Status::Ok();
}

int LibcameraSource::camera_count() const {
  if (impl_ == nullptr || !impl_->manager_started) return 0;
  return static_cast<int>(impl_->manager->cameras().size());
}

const char* LibcameraSource::camera_id_at(int i) const {
  if (impl_ == nullptr || !impl_->manager_started) return "";
  const std::vector<std::shared_ptr<libcamera::Camera>> cams = impl_->manager->cameras();
  if (i < 0 || i >= static_cast<int>(cams.size())) return "";
  impl_->id_scratch = cams[static_cast<std::size_t>(i)]->id();
  return impl_->id_scratch.c_str();
}

Status LibcameraSource::Open(const LibcameraCameraSelector& selector,
                             const LibcameraSourceOptions& options) {
  PIRFNAV_TRY(ValidateLibcameraOptions(options));
  PIRFNAV_TRY(StartManager());
  Impl& m = *impl_;
  m.Teardown();
  m.options = options;
  if (selector.by_index) {
    const std::vector<std::shared_ptr<libcamera::Camera>> cams = m.manager->cameras();
    if (selector.index >= static_cast<int>(cams.size())) {
      return Status::Error(StatusCode::kNotFound,
                           "libcamera: no camera %d (%zu camera%s found)", selector.index,
                           cams.size(), cams.size() == 1 ? "" : "s");
    }
    m.camera = cams[static_cast<std::size_t>(selector.index)];
  } else {
    m.camera = m.manager->get(selector.id);
    if (m.camera == nullptr) {
      return Status::Error(StatusCode::kNotFound, "libcamera: no camera with id '%.120s'",
                           selector.id);
    }
  }
  std::snprintf(m.id, sizeof m.id, "%s", m.camera->id().c_str());
  const int ret = m.camera->acquire();
  if (ret < 0) {
    m.camera.reset();
    return Errno(ret == -EBUSY ? StatusCode::kUnavailable : StatusCode::kInternal,
                 "Camera::acquire", ret);
  }
  m.acquired = true;
  m.lost.store(false, std::memory_order_release);
  m.camera->disconnected.connect(&m, &Impl::OnDisconnected);
  Status s = m.Configure();
  if (!s.ok()) m.Teardown();
  return s;
}

Status LibcameraSource::Impl::Configure() {
  config = camera->generateConfiguration({libcamera::StreamRole::Viewfinder});
  if (config == nullptr || config->size() != 1) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "libcamera: %.120s cannot make a viewfinder stream", id);
  }
  bool found = false;
  for (int i = 0; i < options.format_count && !found; ++i) {
    const libcamera::PixelFormat want = ToPixelFormat(options.formats[i]);
    libcamera::StreamConfiguration& sc = config->at(0);
    sc.pixelFormat = want;
    sc.size = libcamera::Size(static_cast<unsigned>(options.width),
                              static_cast<unsigned>(options.height));
    sc.bufferCount = static_cast<unsigned>(options.buffer_count);
    if (config->validate() == libcamera::CameraConfiguration::Invalid) continue;
    if (config->at(0).pixelFormat != want) continue;  // adjusted to another format
    format = options.formats[i];
    found = true;
  }
  if (!found) {
    std::string offered;
    for (const libcamera::PixelFormat& f : config->at(0).formats().pixelformats()) {
      if (!offered.empty()) offered += ' ';
      offered += f.toString();
    }
    return Status::Error(StatusCode::kInvalidArgument,
                         "libcamera: %.80s offers no format a gray image comes from "
                         "(it offers: %.80s)",
                         id, offered.c_str());
  }
  const int ret = camera->configure(config.get());
  if (ret < 0) return Errno(StatusCode::kInternal, "Camera::configure", ret);
  const libcamera::StreamConfiguration& sc = config->at(0);
  stream = sc.stream();
  width = static_cast<int>(sc.size.width);
  height = static_cast<int>(sc.size.height);
  const std::size_t row_bytes =
      static_cast<std::size_t>(width) * static_cast<std::size_t>(LibcameraFirstPlaneBytesPerPixel(format));
  stride = sc.stride != 0 ? sc.stride : row_bytes;
  plane_bytes = height > 0 ? stride * static_cast<std::size_t>(height - 1) + row_bytes : 0;
  if (stream == nullptr || width <= 0 || height <= 0 || stride < row_bytes) {
    return Status::Error(StatusCode::kInternal,
                         "libcamera: configured stream is unusable (%dx%d, stride %zu)",
                         width, height, stride);
  }
  return Status::Ok();
}

Status LibcameraSource::Start() {
  if (impl_ == nullptr || !impl_->acquired || impl_->config == nullptr) {
    return Status::Error(StatusCode::kFailedPrecondition, "libcamera: Start() before Open()");
  }
  if (impl_->streaming.load(std::memory_order_acquire)) return Status::Ok();
  Status s = impl_->StartStreaming();
  // On failure: back to "configured, not streaming", camera kept for a retry.
  if (!s.ok()) impl_->StopStreaming();
  return s;
}

Status LibcameraSource::Impl::StartStreaming() {
  allocator.reset(new (std::nothrow) libcamera::FrameBufferAllocator(camera));
  if (allocator == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted, "libcamera: out of memory");
  }
  const int got = allocator->allocate(stream);
  if (got < 0) return Errno(StatusCode::kResourceExhausted, "FrameBufferAllocator::allocate", got);
  const std::vector<std::unique_ptr<libcamera::FrameBuffer>>& buffers = allocator->buffers(stream);
  buffer_count = std::min<int>(static_cast<int>(buffers.size()), kMaxBuffers);
  if (buffer_count < 3) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "libcamera: %d buffers allocated, at least 3 are needed", buffer_count);
  }
  buffer_bytes = 0;
  if (LibcameraFirstPlaneBytesPerPixel(format) != 1) {
    const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    luma.reset(new (std::nothrow) std::uint8_t[n]);
    if (luma == nullptr) {
      return Status::Error(StatusCode::kResourceExhausted, "libcamera: out of memory");
    }
    luma_bytes = n;
  }
  for (int i = 0; i < buffer_count; ++i) {
    const libcamera::FrameBuffer* fb = buffers[static_cast<std::size_t>(i)].get();
    const std::vector<libcamera::FrameBuffer::Plane>& planes = fb->planes();
    if (planes.empty() || !planes[0].fd.isValid()) {
      return Status::Error(StatusCode::kInternal, "libcamera: buffer %d has no plane", i);
    }
    // Map every plane that shares the first plane's dmabuf, from its start,
    // so that an offset first plane is covered too.
    const int fd = planes[0].fd.get();
    std::size_t length = 0;
    for (const libcamera::FrameBuffer::Plane& p : planes) {
      if (p.fd.get() != fd) continue;
      const std::size_t offset =
          p.offset == libcamera::FrameBuffer::Plane::kInvalidOffset ? 0 : p.offset;
      length = std::max(length, offset + p.length);
    }
    const std::size_t first_offset =
        planes[0].offset == libcamera::FrameBuffer::Plane::kInvalidOffset ? 0 : planes[0].offset;
    if (planes[0].length < plane_bytes) {
      return Status::Error(StatusCode::kInternal,
                           "libcamera: buffer %d first plane is %u bytes, %zu needed", i,
                           planes[0].length, plane_bytes);
    }
    void* map = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, fd, 0);
    if (map == MAP_FAILED) return Errno(StatusCode::kInternal, "mmap", errno);
    slots[i].map = map;
    slots[i].map_length = length;
    slots[i].plane = static_cast<const std::uint8_t*>(map) + first_offset;
    slots[i].buffer = fb;
    buffer_bytes += length;

    requests[i] = camera->createRequest(static_cast<std::uint64_t>(i));
    if (requests[i] == nullptr) {
      return Status::Error(StatusCode::kResourceExhausted, "libcamera: cannot create request %d", i);
    }
    // addBuffer takes a non-const FrameBuffer: the allocator owns it.
    const int ret = requests[i]->addBuffer(stream, buffers[static_cast<std::size_t>(i)].get());
    if (ret < 0) return Errno(StatusCode::kInternal, "Request::addBuffer", ret);
    slots[i].request = requests[i].get();
  }
  handoff.Reset();
  next_index = static_cast<int>(completed.load(std::memory_order_relaxed));
  stopping.store(false, std::memory_order_release);
  camera->requestCompleted.connect(this, &Impl::OnRequestCompleted);
  int ret = camera->start();
  if (ret < 0) return Errno(StatusCode::kInternal, "Camera::start", ret);
  started = true;
  for (int i = 0; i < buffer_count; ++i) {
    ret = camera->queueRequest(requests[i].get());
    if (ret < 0) return Errno(StatusCode::kInternal, "Camera::queueRequest", ret);
  }
  streaming.store(true, std::memory_order_release);
  return Status::Ok();
}

void LibcameraSource::Impl::StopStreaming() {
  stopping.store(true, std::memory_order_release);
  if (started) (void)camera->stop();  // returns once every request is back
  started = false;
  if (camera != nullptr) camera->requestCompleted.disconnect(this);
  streaming.store(false, std::memory_order_release);
  dropped_before.fetch_add(handoff.dropped(), std::memory_order_relaxed);
  handoff.Reset();
  for (int i = 0; i < kMaxBuffers; ++i) {
    if (slots[i].map != MAP_FAILED) ::munmap(slots[i].map, slots[i].map_length);
    slots[i] = Slot{};
    requests[i].reset();
  }
  if (allocator != nullptr && stream != nullptr) (void)allocator->free(stream);
  allocator.reset();
  buffer_count = 0;
  buffer_bytes = 0;
  luma.reset();
  luma_bytes = 0;
}

void LibcameraSource::Impl::Teardown() {
  StopStreaming();
  if (camera != nullptr) camera->disconnected.disconnect(this);
  config.reset();
  stream = nullptr;
  if (acquired) (void)camera->release();
  acquired = false;
  camera.reset();
}

void LibcameraSource::Stop() {
  if (impl_ != nullptr) impl_->Teardown();
}

Status LibcameraSource::Reopen() {
  if (impl_ == nullptr || impl_->id[0] == '\0') {
    return Status::Error(StatusCode::kFailedPrecondition, "libcamera: Reopen() before Open()");
  }
  impl_->Teardown();
  LibcameraCameraSelector selector;
  selector.by_index = false;
  std::memcpy(selector.id, impl_->id, sizeof selector.id);
  PIRFNAV_TRY(Open(selector, impl_->options));
  return Start();
}

Status LibcameraSource::DoNext(Frame* frame) {
  *frame = Frame{};
  if (impl_ == nullptr) {
    return Status::Error(StatusCode::kFailedPrecondition, "libcamera: out of memory");
  }
  Impl& m = *impl_;
  if (m.lost.load(std::memory_order_acquire)) {
    if (m.camera != nullptr) m.Teardown();
    return Status::Error(StatusCode::kUnavailable, "%.120s: device lost (disconnected)", m.id);
  }
  if (!m.streaming.load(std::memory_order_acquire)) {
    return Status::Error(StatusCode::kFailedPrecondition, "libcamera: Next() before Start()");
  }
  const int slot = m.handoff.Take(std::chrono::milliseconds(m.options.timeout_ms));
  if (m.lost.load(std::memory_order_acquire)) {
    m.Teardown();
    return Status::Error(StatusCode::kUnavailable, "%.120s: device lost (disconnected)", m.id);
  }
  if (slot == LatestFrameHandoff::kNone) {
    return Status::Error(StatusCode::kUnavailable, "%.120s: no frame within %d ms", m.id,
                         m.options.timeout_ms);
  }
  const Impl::Slot& s = m.slots[slot];
  frame->index = s.index;
  frame->name = m.id;
  const libcamera::FrameMetadata& meta = s.buffer->metadata();
  if (meta.status != libcamera::FrameMetadata::FrameSuccess) {
    return Status::Error(StatusCode::kDataLoss, "%.120s: frame %d flagged as an error by the camera",
                         m.id, s.index);
  }
  const libcamera::Span<const libcamera::FrameMetadata::Plane> planes = meta.planes();
  if (!planes.empty() && planes[0].bytesused != 0 && planes[0].bytesused < m.plane_bytes) {
    return Status::Error(StatusCode::kDataLoss,
                         "%.120s: frame %d first plane has %u bytes, %zu needed", m.id, s.index,
                         planes[0].bytesused, m.plane_bytes);
  }
  frame->image = LibcameraFrameLuma(m.format, s.plane, m.stride, m.width, m.height, m.luma.get());
  return Status::Ok();
}

bool LibcameraSource::device_lost() const {
  return impl_ != nullptr && impl_->lost.load(std::memory_order_acquire);
}
bool LibcameraSource::streaming() const {
  return impl_ != nullptr && impl_->streaming.load(std::memory_order_acquire);
}
LibcameraGrayFormat LibcameraSource::format() const {
  return impl_ != nullptr ? impl_->format : LibcameraGrayFormat::kYuv420;
}
int LibcameraSource::width() const { return impl_ != nullptr ? impl_->width : 0; }
int LibcameraSource::height() const { return impl_ != nullptr ? impl_->height : 0; }
std::size_t LibcameraSource::stride() const { return impl_ != nullptr ? impl_->stride : 0; }
const char* LibcameraSource::camera_id() const { return impl_ != nullptr ? impl_->id : ""; }
int LibcameraSource::buffer_count() const { return impl_ != nullptr ? impl_->buffer_count : 0; }
std::size_t LibcameraSource::buffer_bytes() const {
  return impl_ != nullptr ? impl_->buffer_bytes : 0;
}
std::size_t LibcameraSource::luma_bytes() const {
  return impl_ != nullptr ? impl_->luma_bytes : 0;
}
std::uint64_t LibcameraSource::completed() const {
  return impl_ != nullptr ? impl_->completed.load(std::memory_order_relaxed) : 0;
}
std::uint64_t LibcameraSource::dropped() const {
  if (impl_ == nullptr) return 0;
  return impl_->dropped_before.load(std::memory_order_relaxed) + impl_->handoff.dropped();
}

}  // namespace pirfnav
