#include "pirfnav/port/feature_stage.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <ctime>
#include <cstring>
#include <new>

namespace pirfnav {

namespace {

double MsBetween(std::chrono::steady_clock::time_point a,
                 std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double ThreadCpuMs() {
  timespec ts;
  if (::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace

int OnlineCores() {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n >= 1 ? static_cast<int>(n) : 1;
}

FeatureStage::~FeatureStage() {
  Stop();
  FreeAll();
}

void FeatureStage::FreeAll() {
  for (FeatureSlot& s : slots_) {
    ::operator delete[](s.descriptors, std::align_val_t{64});
    delete[] s.points;
    s.descriptors = nullptr;
    s.points = nullptr;
    ::operator delete[](s.verify_descriptors, std::align_val_t{64});
    delete[] s.verify_points;
    s.verify_descriptors = nullptr;
    s.verify_points = nullptr;
  }
  delete[] inline_.image;
  inline_.image = nullptr;
  inline_.image_bytes = 0;
  for (Worker& w : workers_) {
    delete[] w.image;
    w.image = nullptr;
    w.image_bytes = 0;
  }
  n_slots_ = 0;
  n_workers_ = 0;
}

Status FeatureStage::Init(const Config& config, int threads, const FrameDescriber* describer) {
  Stop();
  FreeAll();
  describer_ = describer;
  threads_ = threads < 1 ? 1 : threads;
  n_workers_ = threads_ > 1 ? (threads_ < kMaxWorkers ? threads_ : kMaxWorkers) : 0;
  max_keypoints_ = config.max_keypoints;
  // A stand-in describer gives the keypoints verification sees too.
  verify_capacity_ = 0;
  if (n_workers_ == 0 && describer_ == nullptr) {
    PIRFNAV_TRY(inline_.sift.Init(config));
    PIRFNAV_TRY(inline_.verify_sift.Init(config));
    verify_capacity_ = inline_.verify_sift.capacity();
  }
  for (int i = 0; i < n_workers_; ++i) {
    workers_[i].stage = this;
    if (describer_ != nullptr) continue;
    PIRFNAV_TRY(workers_[i].sift.Init(config));
    PIRFNAV_TRY(workers_[i].verify_sift.Init(config));
    verify_capacity_ = workers_[i].verify_sift.capacity();
  }
  // One slot without workers: the frame described is the one the core
  // gets next. With them: one each, the core's, and one ready ahead.
  n_slots_ = n_workers_ > 0 ? n_workers_ + 1 : 1;
  const auto n = static_cast<std::size_t>(max_keypoints_);
  for (int i = 0; i < n_slots_; ++i) {
    FeatureSlot& s = slots_[i];
    s.descriptors = static_cast<Descriptor*>(
        ::operator new[](sizeof(Descriptor) * n, std::align_val_t{64}, std::nothrow));
    s.points = new (std::nothrow) ImagePoint[n];
    const auto v = static_cast<std::size_t>(verify_capacity_);
    if (v > 0) {
      s.verify_descriptors = static_cast<Descriptor*>(
          ::operator new[](sizeof(Descriptor) * v, std::align_val_t{64}, std::nothrow));
      s.verify_points = new (std::nothrow) ImagePoint[v];
    }
    if (s.descriptors == nullptr || s.points == nullptr ||
        (v > 0 && (s.verify_descriptors == nullptr || s.verify_points == nullptr))) {
      FreeAll();
      return Status::Error(StatusCode::kResourceExhausted,
                           "feature stage: cannot allocate its frame slots");
    }
  }
  return Status::Ok();
}

std::size_t FeatureStage::slot_bytes() const {
  return static_cast<std::size_t>(n_slots_) *
         (sizeof(FeatureSlot) + (sizeof(Descriptor) + sizeof(ImagePoint)) *
                                    static_cast<std::size_t>(max_keypoints_ + verify_capacity_));
}

Status FeatureStage::Start(FrameSource* source, int first, int last) {
  if (source == nullptr || n_slots_ == 0) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "feature stage: Start needs Init and a source");
  }
  Stop();
  source_ = source;
  first_ = first;
  last_ = last;
  next_read_ = 0;
  next_take_ = 0;
  holding_ = false;
  ended_ = false;
  stop_ = false;
  for (bool& r : ready_flag_) r = false;
  for (int i = 0; i < n_workers_; ++i) {
    const int err = pthread_create(&workers_[i].thread, nullptr, &FeatureStage::WorkerMain,
                                   &workers_[i]);
    if (err != 0) {
      Stop();
      return Status::Error(StatusCode::kResourceExhausted,
                           "feature stage: cannot start worker %d: %s", i, std::strerror(err));
    }
    workers_[i].started = true;
  }
  return Status::Ok();
}

void* FeatureStage::WorkerMain(void* worker) {
  Worker* w = static_cast<Worker*>(worker);
  // Downstream first: a worker yields to the core's thread when both want
  // a core (nice + kWorkerNice, this thread only; Linux threads have their
  // own nice value). The frames already read then reach their decision
  // sooner (latency), while the workers still take every cycle the core
  // leaves (throughput).
  const auto tid = static_cast<id_t>(::gettid());
  errno = 0;
  const int nice = ::getpriority(PRIO_PROCESS, tid);
  if (errno == 0) ::setpriority(PRIO_PROCESS, tid, nice + kWorkerNice);
  w->stage->Work(w);
  return nullptr;
}

bool FeatureStage::Read(Worker* w, FeatureSlot* s, GrayImageView* image, bool copy) {
  Frame frame;
  const Status read = source_->Next(&frame);
  s->arrived = std::chrono::steady_clock::now();
  if (read.code() == StatusCode::kOutOfRange) return false;
  if (last_ >= 0 && frame.index > last_) return false;
  s->index = frame.index;
  std::snprintf(s->name, sizeof s->name, "%s", frame.name != nullptr ? frame.name : "");
  s->read = read;
  s->features = Status::Ok();
  s->decode_ms = frame.decode_ms;
  s->features_ms = 0.0;
  s->features_cpu_ms = 0.0;
  s->count = 0;
  s->verify_view = KeypointView{};
  s->width = static_cast<float>(frame.image.width);
  s->described = read.ok() && frame.index >= first_ && !frame.image.empty();
  if (!s->described) return true;
  if (!copy) {
    *image = frame.image;
    return true;
  }
  // The source's buffer is only valid until its next read (by another
  // worker, at once): SIFT runs on a copy.
  const auto width = static_cast<std::size_t>(frame.image.width);
  const std::size_t bytes = width * static_cast<std::size_t>(frame.image.height);
  if (bytes > w->image_bytes) {
    delete[] w->image;
    w->image = new (std::nothrow) std::uint8_t[bytes];
    w->image_bytes = w->image != nullptr ? bytes : 0;
    if (w->image == nullptr) {
      s->described = false;
      s->features = Status::Error(StatusCode::kResourceExhausted,
                                  "feature stage: no memory for a %dx%d frame",
                                  frame.image.width, frame.image.height);
      return true;
    }
  }
  for (int y = 0; y < frame.image.height; ++y) {
    std::memcpy(w->image + static_cast<std::size_t>(y) * width, frame.image.row(y), width);
  }
  *image = GrayImageView{w->image, frame.image.width, frame.image.height,
                         static_cast<std::ptrdiff_t>(width)};
  return true;
}

void FeatureStage::Describe(Worker* w, FeatureSlot* s, const GrayImageView& image) {
  if (!s->described) return;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuMs();
  Result<int> n = describer_ != nullptr
                     ? describer_->Describe(image, s->descriptors, s->points)
                     : w->sift.Extract(image, s->descriptors, s->points);
  if (n.ok()) {
    s->count = n.value();
  } else {
    s->features = n.status();
  }
  // Verification's own detection (SIFT only: verify_capacity_ is 0 with
  // a describer, whatever a worker's extractor kept from an earlier Init).
  if (n.ok() && verify_capacity_ > 0) {
    Result<KeypointView> v =
        w->verify_sift.Describe(image, s->verify_descriptors, s->verify_points);
    if (v.ok()) {
      s->verify_view = v.value();
    } else {
      s->features = v.status();
    }
  }
  s->features_ms = MsBetween(t0, std::chrono::steady_clock::now());
  s->features_cpu_ms = ThreadCpuMs() - c0;
}

void FeatureStage::Work(Worker* w) {
  for (;;) {
    // One reader at a time, so frames are read in the order of their
    // numbers; the ring's own lock is not held while the source blocks (a
    // camera waiting for its next frame), so the core keeps taking the
    // frames already described.
    std::unique_lock<std::mutex> reading(read_mutex_);
    std::int64_t seq;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Frames in use: the one the caller holds, and every one read and
      // not yet handed out; one more may be read while that leaves a slot.
      space_.wait(lock, [&] {
        return stop_ || ended_ || next_read_ - (next_take_ - (holding_ ? 1 : 0)) < n_slots_;
      });
      if (stop_ || ended_) return;
      seq = next_read_++;
    }
    FeatureSlot* s = &slots_[seq % n_slots_];
    GrayImageView image;
    const bool more = Read(w, s, &image, true);
    reading.unlock();
    if (!more) {
      std::lock_guard<std::mutex> lock(mutex_);
      --next_read_;  // nothing was read as `seq`, the last number given out
      ended_ = true;
      ready_.notify_all();
      space_.notify_all();  // the other workers end too
      return;
    }
    // The slot and the copy are this worker's alone until published.
    Describe(w, s, image);
    std::lock_guard<std::mutex> lock(mutex_);
    ready_flag_[seq % n_slots_] = true;
    ready_.notify_all();
  }
}

void FeatureStage::StopReading() {
  if (n_workers_ == 0) {
    ended_ = true;
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ended_ = true;
  space_.notify_all();
  ready_.notify_all();
}

Status FeatureStage::Next(const FeatureSlot** slot) {
  *slot = nullptr;
  if (source_ == nullptr) {
    return Status::Error(StatusCode::kFailedPrecondition, "feature stage: not started");
  }
  if (n_workers_ == 0) {
    GrayImageView image;
    FeatureSlot* s = &slots_[0];
    // One thread: SIFT runs before the source is read again, on its own
    // buffer.
    if (ended_ || !Read(&inline_, s, &image, false)) {
      ended_ = true;
      return Status::Error(StatusCode::kOutOfRange, "end of frames");
    }
    Describe(&inline_, s, image);
    *slot = s;
    return Status::Ok();
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (holding_) {
    holding_ = false;  // the slot handed out last time goes back
    space_.notify_all();
  }
  const int at = static_cast<int>(next_take_ % n_slots_);
  ready_.wait(lock, [&] { return ready_flag_[at] || (ended_ && next_take_ == next_read_); });
  if (!ready_flag_[at]) return Status::Error(StatusCode::kOutOfRange, "end of frames");
  ready_flag_[at] = false;
  ++next_take_;
  holding_ = true;
  *slot = &slots_[at];
  return Status::Ok();
}

void FeatureStage::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    space_.notify_all();
  }
  for (int i = 0; i < n_workers_; ++i) {
    if (!workers_[i].started) continue;
    pthread_join(workers_[i].thread, nullptr);
    workers_[i].started = false;
  }
}

}  // namespace pirfnav
