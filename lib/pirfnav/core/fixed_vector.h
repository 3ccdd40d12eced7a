// FixedVector<T>: a vector over storage handed in once (from the Arena).
//
// Policy when full: TryPush returns false and changes nothing; there is no
// growth path. Capacity is a run-time value so that one instantiation per
// element type serves every configured capacity.
#pragma once

#include <cassert>
#include <cstddef>

namespace pirfnav {

template <typename T>
class FixedVector {
 public:
  FixedVector() = default;
  void Attach(T* storage, std::size_t capacity) {
    data_ = storage;
    capacity_ = capacity;
    size_ = 0;
  }

  [[nodiscard]] bool TryPush(const T& value) {
    if (size_ == capacity_) return false;
    data_[size_++] = value;
    return true;
  }
  void Clear() { size_ = 0; }
  // Shrinks (never grows) the logical size.
  void Truncate(std::size_t n) {
    if (n < size_) size_ = n;
  }
  // Grows into already-written storage (e.g. after a bulk copy into data()).
  void Resize(std::size_t n) {
    assert(n <= capacity_);
    size_ = n;
  }

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  T* data() { return data_; }
  const T* data() const { return data_; }
  T& operator[](std::size_t i) {
    assert(i < size_);
    return data_[i];
  }
  const T& operator[](std::size_t i) const {
    assert(i < size_);
    return data_[i];
  }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  T& back() { return (*this)[size_ - 1]; }

 private:
  T* data_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t size_ = 0;
};

}  // namespace pirfnav
