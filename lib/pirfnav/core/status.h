// Status and Result<T>: the only error channel of pirfnav.
//
// The core is built with -fno-exceptions. Every runtime failure (bad config,
// corrupt image, full store, camera gone) travels back as a Status; asserts
// are kept for broken invariants only. A Status carries a short message in
// an inline buffer so that naming the failing field or file never allocates.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <utility>

namespace pirfnav {

enum class StatusCode : unsigned char {
  kOk = 0,
  kInvalidArgument,    // caller passed a value outside its documented range
  kResourceExhausted,  // a fixed capacity is full
  kUnavailable,        // source has no frame now (timeout, device busy)
  kDataLoss,           // input is corrupt or truncated
  kNotFound,           // file, device or field does not exist
  kOutOfRange,         // end of a finite source
  kFailedPrecondition, // call made in the wrong state (e.g. before Init)
  kInternal,           // a library below us failed unexpectedly
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  static constexpr std::size_t kMessageCapacity = 192;

  constexpr Status() = default;
  static Status Ok() { return Status(); }
  // printf-style message; truncated (never overflowed) at kMessageCapacity.
  static Status Error(StatusCode code, const char* format, ...)
      __attribute__((format(printf, 2, 3)));

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const char* message() const { return message_; }
  // Discards the status on purpose; documents that the caller looked.
  void IgnoreError() const {}

 private:
  StatusCode code_ = StatusCode::kOk;
  char message_[kMessageCapacity] = {};
};

// A value or the reason there is none. T must be default-constructible.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(status) {}     // NOLINT: implicit by design
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() { return value_; }
  const T& value() const { return value_; }

 private:
  Status status_;
  T value_{};
};

}  // namespace pirfnav

// Early return of a failed Status from a function returning Status.
#define PIRFNAV_TRY(expr)                        \
  do {                                           \
    ::pirfnav::Status pirfnav_try_ = (expr);     \
    if (!pirfnav_try_.ok()) return pirfnav_try_; \
  } while (0)
