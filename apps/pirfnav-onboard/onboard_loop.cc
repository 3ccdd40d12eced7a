#include "onboard_loop.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <thread>

#include "json_line.h"

namespace pirfnav {
namespace {

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// CPU time of the calling thread: with one OpenCV thread, the frame's own
// compute, whatever else the machine is doing.
std::int64_t ThreadCpuNs() {
  timespec ts;
  if (::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

bool Stopped(const volatile std::sig_atomic_t* stop) { return stop != nullptr && *stop != 0; }

// Resident set size in kB from /proc/self/statm (POSIX read into a stack
// buffer: no allocation), or -1 where there is no /proc.
long long ResidentKb() {
  const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[128];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return -1;
  buf[n] = '\0';
  char* p = buf;
  (void)std::strtoll(p, &p, 10);  // total program size
  const long long pages = std::strtoll(p, &p, 10);
  return pages * (::sysconf(_SC_PAGESIZE) / 1024);
}

}  // namespace

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kSignal: return "signal";
    case StopReason::kMaxFrames: return "max_frames";
    case StopReason::kEndOfSource: return "end_of_source";
    case StopReason::kError: return "error";
  }
  return "?";
}

double OnboardLoop::Now() const { return static_cast<double>(SteadyNs() - start_ns_) * 1e-9; }

void OnboardLoop::Write(JsonLine& line) {
  if (!Emit(out_, line)) output_failed_ = true;
}

int OnboardLoop::Run(const volatile std::sig_atomic_t* stop) {
  start_ns_ = SteadyNs();
  totals_ = LoopTotals{};
  latency_.Clear();
  cpu_latency_.Clear();
  output_failed_ = false;
  last_health_ = 0.0;
  last_health_processed_ = 0;
  next_health_ = settings_.health_seconds > 0 ? settings_.health_seconds : 0.0;
  int exit_code = kExitOk;
  reason_ = StopReason::kEndOfSource;
  const Status started = stage_->Start(source_);
  if (!started.ok()) {
    JsonLine j("error");
    j.Num("t", Now(), 3).Str("source", settings_.source_name).Str("message", started.message());
    Write(j);
    Summary(Now(), kExitRuntime);
    return kExitRuntime;
  }

  bool draining = false;
  for (;;) {
    if (Stopped(stop) && !draining) {
      // A signal: read no further, but decide the frames already read (at
      // most one per feature worker and one ready), so none is lost.
      reason_ = StopReason::kSignal;
      stage_->StopReading();
      draining = true;
    }
    if (output_failed_) {
      reason_ = StopReason::kError;
      exit_code = kExitRuntime;
      break;
    }
    if (settings_.max_frames > 0 && totals_.frames >= settings_.max_frames) {
      reason_ = StopReason::kMaxFrames;
      break;
    }
    const FeatureSlot* slot = nullptr;
    const Status next = stage_->Next(&slot);
    if (next.code() == StatusCode::kOutOfRange) {
      if (!draining) reason_ = StopReason::kEndOfSource;
      break;
    }
    const FeatureSlot& frame = *slot;
    const Status& s = frame.read;
    if (s.ok()) {
      OnFrame(frame);
    } else if (s.code() == StatusCode::kUnavailable) {
      // A timeout, or the camera is gone.
      if (control_ != nullptr && control_->lost() && !Reconnect(s, stop)) {
        continue;  // stopped while reconnecting (signal or output): see above
      }
    } else if (s.code() == StatusCode::kFailedPrecondition ||
               s.code() == StatusCode::kInternal) {
      JsonLine j("error");
      j.Num("t", Now(), 3).Str("source", settings_.source_name).Str("message", s.message());
      Write(j);
      reason_ = StopReason::kError;
      exit_code = kExitRuntime;
      break;
    } else {
      OnSourceError(frame, s);  // a bad frame: counted, reported, go on
    }
    MaybeHealth(Now());
  }
  // The workers stop before the map is saved: nothing reads on.
  stage_->Stop();
  // The map is saved however the loop ended (a signal included).
  if (settings_.checkpoint != nullptr && !SaveMap()) exit_code = kExitRuntime;
  if (output_failed_) exit_code = kExitRuntime;
  Summary(Now(), exit_code);
  return output_failed_ ? kExitRuntime : exit_code;
}

void OnboardLoop::OnFrame(const FeatureSlot& frame) {
  ++totals_.frames;
  FrameResult r;
  const std::int64_t c0 = ThreadCpuNs();
  const int index = frame.index + settings_.frame_offset;
  const Status p = processor_->Process(index, frame, &r);
  const double ms =
      frame.decode_ms +
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - frame.arrived)
          .count();
  cpu_latency_.Add(frame.features_cpu_ms + static_cast<double>(ThreadCpuNs() - c0) * 1e-6);
  r.time.decode_ms = frame.decode_ms;
  ++totals_.processed;
  latency_.Add(ms);
  const double now = Now();
  if (!p.ok() || r.decision == Decision::kBadImage) {
    ++totals_.bad_frames;
    JsonLine j("bad_frame");
    j.Num("t", now, 3).Int("frame", index).Str("reason", ReasonName(r.reason));
    j.Str("message", p.ok() ? "" : p.message()).Num("ms", ms, 2);
    Write(j);
  } else if (r.decision == Decision::kLoopClosure) {
    ++totals_.loop_closures;
    JsonLine j("loop_closure");
    j.Num("t", now, 3).Int("frame", index).Int("matched_frame", r.matched_frame);
    j.Int("matched_location", r.matched_location).Num("score", r.score, 3).Num("ms", ms, 2);
    Write(j);
  } else {
    ++totals_.new_places;
    totals_.store_full += r.store == StoreOutcome::kStoreFull;
    JsonLine j("new_place");
    j.Num("t", now, 3).Int("frame", index);
    j.Int("location", r.store == StoreOutcome::kAdded ? r.n_locations - 1 : -1);
    j.Str("store", StoreOutcomeName(r.store)).Int("n_pirf", r.n_pirf).Num("ms", ms, 2);
    Write(j);
  }
  if (settings_.checkpoint != nullptr && settings_.save_every > 0 &&
      totals_.processed % settings_.save_every == 0) {
    SaveMap();  // a failure is reported; the next period tries again
  }
}

bool OnboardLoop::SaveMap() {
  MapCheckpoint* c = settings_.checkpoint;
  const std::int64_t t0 = SteadyNs();
  const Status s = c->Save();
  const double ms = static_cast<double>(SteadyNs() - t0) * 1e-6;
  JsonLine j(s.ok() ? "map_saved" : "map_save_failed");
  j.Num("t", Now(), 3).Int("frame", c->last_frame()).Str("path", c->path());
  if (s.ok()) {
    j.UInt("bytes", c->bytes()).Int("locations", c->locations()).Num("ms", ms, 1);
  } else {
    j.Str("message", s.message());
  }
  Write(j);
  return s.ok();
}

void OnboardLoop::OnSourceError(const FeatureSlot& frame, const Status& status) {
  ++totals_.frames;
  ++totals_.bad_frames;
  JsonLine j("bad_frame");
  j.Num("t", Now(), 3).Int("frame", frame.index + settings_.frame_offset);
  j.Str("reason", "decode_error");
  j.Str("message", status.message());
  Write(j);
}

bool OnboardLoop::Reconnect(const Status& why, const volatile std::sig_atomic_t* stop) {
  ++totals_.camera_lost;
  const double lost_at = Now();
  {
    JsonLine j("camera_lost");
    j.Num("t", lost_at, 3).Str("source", settings_.source_name).Str("message", why.message());
    Write(j);
  }
  Backoff backoff(settings_.backoff_initial_s, settings_.backoff_max_s);
  int attempts = 0;
  while (!Stopped(stop) && !output_failed_) {
    // Sleep the backoff in short steps: a signal, and the health lines,
    // must not wait for it.
    const double until = Now() + backoff.Next();
    for (double now = Now(); now < until && !Stopped(stop); now = Now()) {
      MaybeHealth(now);
      const double left = until - now;
      std::this_thread::sleep_for(
          std::chrono::duration<double>(left < 0.05 ? left : 0.05));
    }
    if (Stopped(stop)) break;
    ++attempts;
    // No worker reads while the device is reopened.
    Status r;
    stage_->WithSourceLocked([&] { r = control_->Reopen(); });
    if (r.ok()) {
      ++totals_.camera_back;
      JsonLine j("camera_back");
      const double now = Now();
      j.Num("t", now, 3).Str("source", settings_.source_name).Int("attempts", attempts);
      j.Num("down_s", now - lost_at, 3);
      Write(j);
      return true;
    }
  }
  return false;
}

void OnboardLoop::MaybeHealth(double now) {
  if (settings_.health_seconds <= 0 || now < next_health_) return;
  Health(now);
  // The next one a full period after this one, even if this one was late.
  next_health_ = now + settings_.health_seconds;
}

void OnboardLoop::Health(double now) {
  const double dt = now - last_health_;
  const long long n = totals_.processed - last_health_processed_;
  const StoreFill fill = processor_->fill();
  JsonLine j("health");
  j.Num("t", now, 3).Int("frames", totals_.frames).Int("processed", totals_.processed);
  j.Int("threads", settings_.threads);
  j.Num("fps", dt > 0 ? static_cast<double>(n) / dt : 0.0, 2);
  j.Num("ms_p50", latency_.Percentile(50), 2).Num("ms_p99", latency_.Percentile(99), 2);
  j.Int("ms_window", latency_.count());
  j.Num("cpu_ms_p50", cpu_latency_.Percentile(50), 2).Num("cpu_ms_p99", cpu_latency_.Percentile(99), 2);
  j.UInt("dropped", Dropped());
  j.Int("locations", fill.locations).Int("locations_capacity", fill.locations_capacity);
  j.UInt("pirfs", fill.pirfs).UInt("pirfs_capacity", fill.pirfs_capacity);
  j.Int("rss_kb", ResidentKb());
  Write(j);
  last_health_ = now;
  last_health_processed_ = totals_.processed;
}

void OnboardLoop::Summary(double now, int exit_code) {
  const StoreFill fill = processor_->fill();
  JsonLine j("summary");
  j.Num("t", now, 3).Str("reason", StopReasonName(reason_)).Int("exit_code", exit_code);
  j.Int("frames", totals_.frames).Int("processed", totals_.processed);
  j.Int("threads", settings_.threads);
  j.Int("new_places", totals_.new_places).Int("loop_closures", totals_.loop_closures);
  j.Int("bad_frames", totals_.bad_frames).UInt("dropped", Dropped());
  j.Int("camera_lost", totals_.camera_lost).Num("seconds", now, 3);
  j.Num("fps", now > 0 ? static_cast<double>(totals_.processed) / now : 0.0, 2);
  j.Num("ms_p50", latency_.Percentile(50), 2).Num("ms_p99", latency_.Percentile(99), 2);
  j.Int("ms_window", latency_.count());
  j.Num("cpu_ms_p50", cpu_latency_.Percentile(50), 2).Num("cpu_ms_p99", cpu_latency_.Percentile(99), 2);
  j.Int("locations", fill.locations).Int("locations_capacity", fill.locations_capacity);
  j.UInt("pirfs", fill.pirfs).UInt("pirfs_capacity", fill.pirfs_capacity);
  j.Int("store_full", totals_.store_full).UInt("forget_events", fill.forget_events);
  j.UInt("forgotten_locations", fill.forgotten_locations).UInt("removed_pirfs", fill.removed_pirfs);
  j.Int("rss_kb", ResidentKb());
  Write(j);
}

}  // namespace pirfnav
