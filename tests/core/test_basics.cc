// Status / Result / PIRFNAV_TRY, Arena, FixedVector, Rng.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <tuple>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/fixed_vector.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/core/status.h"

namespace pirfnav {
namespace {

TEST_CASE("Status: default is OK with an empty message") {
  const Status s;
  CHECK(s.ok());
  CHECK(s.code() == StatusCode::kOk);
  CHECK(std::string(s.message()).empty());
  CHECK(Status::Ok().ok());
}

TEST_CASE("Status: Error formats its message and keeps the code") {
  const Status s = Status::Error(StatusCode::kNotFound, "file %s line %d", "a.txt", 7);
  CHECK_FALSE(s.ok());
  CHECK(s.code() == StatusCode::kNotFound);
  CHECK(std::string(s.message()) == "file a.txt line 7");
}

TEST_CASE("Status: a long message is truncated at kMessageCapacity - 1 chars") {
  std::string long_text(500, 'x');
  const Status s = Status::Error(StatusCode::kInternal, "%s", long_text.c_str());
  // vsnprintf writes at most capacity-1 = 191 characters plus the NUL.
  CHECK(std::strlen(s.message()) == Status::kMessageCapacity - 1);
  CHECK(std::string(s.message()) == std::string(191, 'x'));
}

TEST_CASE("StatusCodeName names every code") {
  CHECK(std::string(StatusCodeName(StatusCode::kOk)) == "OK");
  CHECK(std::string(StatusCodeName(StatusCode::kInvalidArgument)) == "INVALID_ARGUMENT");
  CHECK(std::string(StatusCodeName(StatusCode::kResourceExhausted)) == "RESOURCE_EXHAUSTED");
  CHECK(std::string(StatusCodeName(StatusCode::kUnavailable)) == "UNAVAILABLE");
  CHECK(std::string(StatusCodeName(StatusCode::kDataLoss)) == "DATA_LOSS");
  CHECK(std::string(StatusCodeName(StatusCode::kNotFound)) == "NOT_FOUND");
  CHECK(std::string(StatusCodeName(StatusCode::kOutOfRange)) == "OUT_OF_RANGE");
  CHECK(std::string(StatusCodeName(StatusCode::kFailedPrecondition)) == "FAILED_PRECONDITION");
  CHECK(std::string(StatusCodeName(StatusCode::kInternal)) == "INTERNAL");
}

Result<int> Half(int x) {
  if (x % 2 != 0) return Status::Error(StatusCode::kInvalidArgument, "%d is odd", x);
  return x / 2;
}

TEST_CASE("Result: holds a value or a status") {
  Result<int> a = Half(10);
  REQUIRE(a.ok());
  CHECK(a.value() == 5);
  CHECK(a.status().ok());

  Result<int> b = Half(3);
  CHECK_FALSE(b.ok());
  CHECK(b.status().code() == StatusCode::kInvalidArgument);
  CHECK(std::string(b.status().message()) == "3 is odd");
  CHECK(b.value() == 0);  // default-constructed T
}

int g_calls = 0;
Status Step(bool fail) {
  ++g_calls;
  return fail ? Status::Error(StatusCode::kDataLoss, "step %d failed", g_calls)
              : Status::Ok();
}
Status ThreeSteps(bool fail_second) {
  PIRFNAV_TRY(Step(false));
  PIRFNAV_TRY(Step(fail_second));
  PIRFNAV_TRY(Step(false));
  return Status::Ok();
}

TEST_CASE("PIRFNAV_TRY: returns the first failure, evaluates each expression once") {
  g_calls = 0;
  CHECK(ThreeSteps(false).ok());
  CHECK(g_calls == 3);

  g_calls = 0;
  const Status s = ThreeSteps(true);
  CHECK(s.code() == StatusCode::kDataLoss);
  CHECK(std::string(s.message()) == "step 2 failed");
  CHECK(g_calls == 2);  // the third step never ran
}

// ---------------------------------------------------------------- Arena

TEST_CASE("Arena: sizing pass counts bytes + worst-case alignment per Take") {
  Arena arena;
  arena.BeginSizing();
  // Every Take pads by max(alignof(T), 64) = 64 in sizing mode.
  CHECK(arena.Take<int>(10) == nullptr);            // 10*4 + 64 = 104
  CHECK(arena.used() == 104);
  CHECK(arena.Take<Descriptor>(2) == nullptr);      // 2*512 + 64 = 1088
  CHECK(arena.used() == 104 + 1088);
  CHECK(arena.Take<std::uint8_t>(1) == nullptr);    // 1 + 64 = 65
  CHECK(arena.used() == 1192 + 65);
}

template <typename Fn>
std::size_t SizeOf(Fn&& carve) {
  Arena a;
  a.BeginSizing();
  carve(a);
  return a.used();
}

TEST_CASE("Arena: a block of the sized byte count satisfies the carving pass") {
  auto carve = [](Arena& a) {
    int* p = a.Take<int>(10);
    Descriptor* d = a.Take<Descriptor>(2);
    std::uint8_t* u = a.Take<std::uint8_t>(1);
    return std::make_tuple(p, d, u);
  };
  const std::size_t bytes = SizeOf(carve);
  REQUIRE(bytes == 1257);

  SUBCASE("owned block (Allocate)") {
    Arena a;
    REQUIRE(a.Allocate(bytes).ok());
    CHECK(a.capacity() == bytes);
    auto [p, d, u] = carve(a);
    REQUIRE(p != nullptr);
    REQUIRE(d != nullptr);
    REQUIRE(u != nullptr);
    CHECK(reinterpret_cast<std::uintptr_t>(p) % 64 == 0);
    CHECK(reinterpret_cast<std::uintptr_t>(d) % 64 == 0);
    CHECK(reinterpret_cast<std::uintptr_t>(u) % 64 == 0);
    // The heap block is 64-aligned: ints at 0..40, descriptors at 64..1088,
    // the byte at 1088, so 1089 bytes used.
    CHECK(a.used() == 1089);
    CHECK(a.used() <= bytes);
    // Zero-initialised.
    for (int i = 0; i < 10; ++i) CHECK(p[i] == 0);
    CHECK(d[1].v[127] == 0.f);
    CHECK(*u == 0);
  }
  SUBCASE("caller buffer at every misalignment 0..63") {
    static unsigned char storage[4096] __attribute__((aligned(64)));
    for (int off = 0; off < 64; ++off) {
      Arena a;
      REQUIRE(a.Adopt(storage + off, bytes).ok());
      auto [p, d, u] = carve(a);
      CHECK(p != nullptr);
      CHECK(d != nullptr);
      CHECK(u != nullptr);
      CHECK(a.used() <= bytes);
    }
  }
}

TEST_CASE("Arena: exhausted block returns nullptr, Adopt(nullptr) is rejected") {
  Arena a;
  REQUIRE(a.Allocate(100).ok());
  CHECK(a.Take<int>(10) != nullptr);  // bytes 0..40
  CHECK(a.used() == 40);
  // Next Take starts at 64 and needs 80 bytes: 144 > 100.
  CHECK(a.Take<int>(20) == nullptr);
  CHECK(a.used() == 40);  // unchanged
  // 36 bytes fit exactly (64 + 36 = 100).
  CHECK(a.Take<std::uint8_t>(36) != nullptr);
  CHECK(a.used() == 100);

  Arena b;
  const Status s = b.Adopt(nullptr, 10);
  CHECK(s.code() == StatusCode::kInvalidArgument);
}

// ---------------------------------------------------------------- FixedVector

TEST_CASE("FixedVector: TryPush refuses when full and changes nothing") {
  int storage[3] = {};
  FixedVector<int> v;
  v.Attach(storage, 3);
  CHECK(v.empty());
  CHECK(v.capacity() == 3);
  CHECK(v.TryPush(10));
  CHECK(v.TryPush(20));
  CHECK(v.TryPush(30));
  CHECK(v.full());
  CHECK_FALSE(v.TryPush(40));
  CHECK(v.size() == 3);
  CHECK(v[0] == 10);
  CHECK(v[1] == 20);
  CHECK(v[2] == 30);
  CHECK(v.back() == 30);
  int sum = 0;
  for (int x : v) sum += x;
  CHECK(sum == 60);

  v.Truncate(5);  // never grows
  CHECK(v.size() == 3);
  v.Truncate(1);
  CHECK(v.size() == 1);
  CHECK_FALSE(v.full());
  CHECK(v.TryPush(99));
  CHECK(v[1] == 99);
  v.Resize(3);  // grows into written storage: storage[2] still holds 30
  CHECK(v[2] == 30);
  v.Clear();
  CHECK(v.empty());
  CHECK(v.TryPush(1));
  CHECK(storage[0] == 1);
}

// ---------------------------------------------------------------- Rng

TEST_CASE("Rng: splitmix64 reference values and determinism") {
  // Reference outputs of splitmix64 from state 0 (Vigna's reference code).
  Rng r(0);
  CHECK(r.Next() == 0xE220A8397B1DCDAFull);
  CHECK(r.Next() == 0x6E789E6AA1B965F4ull);
  CHECK(r.Next() == 0x06C45D188009454Full);

  Rng a(42), b(42), c(43);
  bool all_equal = true, any_diff_c = false;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.Next();
    all_equal = all_equal && x == b.Next();
    any_diff_c = any_diff_c || x != c.Next();
  }
  CHECK(all_equal);
  CHECK(any_diff_c);

  // state()/set_state() replays the sequence.
  Rng d(7);
  d.Next();
  const std::uint64_t saved = d.state();
  const std::uint64_t x1 = d.Next();
  d.set_state(saved);
  CHECK(d.Next() == x1);
}

TEST_CASE("Rng: Below stays below its bound and covers the range evenly") {
  Rng r(123);
  for (int i = 0; i < 100; ++i) CHECK(r.Below(1) == 0u);

  int counts[7] = {};
  bool in_range = true;
  const int draws = 70000;
  for (int i = 0; i < draws; ++i) {
    const std::uint32_t x = r.Below(7);
    in_range = in_range && x < 7u;
    if (x < 7u) ++counts[x];
  }
  CHECK(in_range);
  // Expected 10000 each; binomial sd = sqrt(70000 * 1/7 * 6/7) ~ 92.6, so
  // +-600 is more than 6 sd.
  for (int k = 0; k < 7; ++k) {
    CHECK(counts[k] > 9400);
    CHECK(counts[k] < 10600);
  }

  // A bound near 2^32 (the rejection branch matters most there).
  const std::uint32_t big = 0xF0000001u;
  bool big_ok = true;
  for (int i = 0; i < 10000; ++i) big_ok = big_ok && r.Below(big) < big;
  CHECK(big_ok);
}

}  // namespace
}  // namespace pirfnav
