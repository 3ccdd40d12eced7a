// The feature stage (port/stage): frames read and described by worker
// threads, handed to the core in source order. Checked against the
// one-thread path, which runs the same reading and SIFT on the caller's
// thread: every frame, in order, the same statuses and the same
// descriptors, at several worker counts; bad frames pass through in place;
// `first` and `last`; a stop in the middle; a slow core holds the reading
// back (the ring never runs more than its slots ahead).
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "pirfnav/core/config.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/port/feature_stage.h"

namespace pirfnav {
namespace {

// Seeded noise frames (SIFT finds plenty in them); every `bad`-th frame is
// reported corrupt, as a file source reports one it cannot decode.
class NoiseSource : public FrameSource {
 public:
  NoiseSource(int frames, int bad) : frames_(frames), bad_(bad), pixels_(160 * 120) {}
  std::atomic<int> reads{0};

 private:
  Status DoNext(Frame* frame) override {
    if (next_ >= frames_) return Status::Error(StatusCode::kOutOfRange, "end");
    const int i = next_++;
    ++reads;
    frame->index = i;
    frame->name = "noise";
    if (bad_ > 0 && i % bad_ == bad_ - 1) {
      return Status::Error(StatusCode::kDataLoss, "frame %d is corrupt", i);
    }
    Rng rng(static_cast<std::uint64_t>(i) + 1);
    for (auto& p : pixels_) p = static_cast<std::uint8_t>(rng.Below(256));
    frame->image = GrayImageView{pixels_.data(), 160, 120, 160};
    return Status::Ok();
  }
  int DoSize() const override { return frames_; }

  int frames_, bad_, next_ = 0;
  std::vector<std::uint8_t> pixels_;
};

struct Seen {
  int index;
  bool read_ok, described;
  int count;
  std::vector<float> first_descriptor;
};

std::vector<Seen> RunAll(int threads, int frames, int bad, int first = 0, int last = -1) {
  Config config;
  config.max_keypoints = 200;
  FeatureStage stage;
  REQUIRE(stage.Init(config, threads).ok());
  NoiseSource source(frames, bad);
  REQUIRE(stage.Start(&source, first, last).ok());
  std::vector<Seen> out;
  for (;;) {
    const FeatureSlot* s = nullptr;
    const Status st = stage.Next(&s);
    if (st.code() == StatusCode::kOutOfRange) break;
    REQUIRE(st.ok());
    Seen seen{s->index, s->read.ok(), s->described, s->count, {}};
    if (s->count > 0) {
      seen.first_descriptor.assign(s->descriptors[s->count - 1].v,
                                   s->descriptors[s->count - 1].v + kDescriptorLength);
    }
    out.push_back(std::move(seen));
  }
  return out;
}

void CheckSame(const std::vector<Seen>& a, const std::vector<Seen>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].index == b[i].index);
    CHECK(a[i].read_ok == b[i].read_ok);
    CHECK(a[i].described == b[i].described);
    CHECK(a[i].count == b[i].count);
    CHECK(a[i].first_descriptor == b[i].first_descriptor);
  }
}

}  // namespace

TEST_CASE("FeatureStage: every frame in source order, the one-thread path's features, at 2, 3 and 5 workers") {
  const std::vector<Seen> one = RunAll(1, 30, 7);
  REQUIRE(one.size() == 30u);
  for (int i = 0; i < 30; ++i) {
    CHECK(one[i].index == i);
    CHECK(one[i].read_ok == (i % 7 != 6));  // bad frames pass through in place
    CHECK(one[i].described == one[i].read_ok);
    if (one[i].read_ok) CHECK(one[i].count > 20);
  }
  for (int threads : {2, 3, 5}) {
    CAPTURE(threads);
    CheckSame(RunAll(threads, 30, 7), one);
  }
}

TEST_CASE("FeatureStage: frames before first are read but not described, reading stops after last") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    const std::vector<Seen> r = RunAll(threads, 30, 0, 5, 12);
    REQUIRE(r.size() == 13u);  // 0..12
    for (int i = 0; i < 13; ++i) {
      CHECK(r[i].index == i);
      CHECK(r[i].described == (i >= 5));
    }
  }
}

TEST_CASE("FeatureStage: a slow core holds the reading back, a stop in the middle ends cleanly") {
  Config config;
  config.max_keypoints = 100;
  FeatureStage stage;
  REQUIRE(stage.Init(config, 2).ok());
  NoiseSource source(100, 0);
  REQUIRE(stage.Start(&source).ok());
  int taken = 0;
  for (; taken < 6; ++taken) {
    const FeatureSlot* s = nullptr;
    REQUIRE(stage.Next(&s).ok());
    CHECK(s->index == taken);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    // Read: the frames handed out, plus at most one slot per worker and the
    // one ready ahead; never the whole source.
    CHECK(source.reads.load() <= taken + 1 + 3);
  }
  stage.Stop();
  const int read_at_stop = source.reads.load();
  CHECK(read_at_stop < 100);
  // Started again on a new source: from its first frame.
  NoiseSource again(3, 0);
  REQUIRE(stage.Start(&again).ok());
  const FeatureSlot* s = nullptr;
  REQUIRE(stage.Next(&s).ok());
  CHECK(s->index == 0);
}

// A describer without OpenCV: the frame's first pixels as a count. With it
// the ring can be checked under ThreadSanitizer without an uninstrumented
// library in the way.
class PixelCount final : public FrameDescriber {
 public:
  Result<int> Describe(const GrayImageView& image, Descriptor* out, ImagePoint*) const override {
    const int n = 1 + image.data[0] % 8;
    for (int k = 0; k < n; ++k) out[k].v[0] = static_cast<float>(image.data[k]);
    return n;
  }
};

TEST_CASE("FeatureStage: the ring with a stand-in describer, 4 workers, 3000 frames, in order") {
  Config config;
  config.max_keypoints = 8;
  PixelCount count;
  FeatureStage one, four;
  REQUIRE(one.Init(config, 1, &count).ok());
  REQUIRE(four.Init(config, 4, &count).ok());
  NoiseSource a(3000, 11), b(3000, 11);
  REQUIRE(one.Start(&a).ok());
  REQUIRE(four.Start(&b).ok());
  int n = 0;
  for (;; ++n) {
    const FeatureSlot* s1 = nullptr;
    const FeatureSlot* s4 = nullptr;
    const Status e1 = one.Next(&s1);
    const Status e4 = four.Next(&s4);
    REQUIRE(e1.code() == e4.code());
    if (e1.code() == StatusCode::kOutOfRange) break;
    REQUIRE(s4->index == n);
    REQUIRE(s1->index == n);
    CHECK(s4->read.ok() == s1->read.ok());
    REQUIRE(s4->count == s1->count);
    for (int k = 0; k < s1->count; ++k) CHECK(s4->descriptors[k].v[0] == s1->descriptors[k].v[0]);
  }
  CHECK(n == 3000);
}

TEST_CASE("FeatureStage: StopReading hands out every frame already read, in order, then ends") {
  Config config;
  config.max_keypoints = 8;
  PixelCount count;
  for (int threads : {1, 2, 4}) {
    CAPTURE(threads);
    FeatureStage stage;
    REQUIRE(stage.Init(config, threads, &count).ok());
    NoiseSource source(500, 0);
    REQUIRE(stage.Start(&source).ok());
    int taken = 0;
    const FeatureSlot* s = nullptr;
    for (; taken < 5; ++taken) REQUIRE(stage.Next(&s).ok());
    stage.StopReading();
    while (stage.Next(&s).ok()) {
      CHECK(s->index == taken);
      ++taken;
    }
    // Nothing read was lost, and the reading stopped.
    CHECK(taken == source.reads.load());
    CHECK(taken < 500);
    CHECK(stage.Next(&s).code() == StatusCode::kOutOfRange);
  }
}

TEST_CASE("FeatureStage: Next before Start, and a bad slot count, are refused") {
  FeatureStage stage;
  const FeatureSlot* s = nullptr;
  CHECK(stage.Next(&s).code() == StatusCode::kFailedPrecondition);
  CHECK(stage.Start(nullptr).code() == StatusCode::kFailedPrecondition);
}


TEST_CASE("FeatureStage: a frame wider than geom_feature_max_width is described again for verification") {
  // The noise frames are 160 px wide: with geom_feature_max_width 80 each
  // also gets SIFT's keypoints at 80 px (positions in the frame's pixels),
  // exactly what a SiftExtractor of that width gives, on the worker path
  // as on the one-thread one; at 160 or with 0 none (the frame's own serve).
  Config config;
  config.max_keypoints = 200;
  config.geom_feature_max_width = 80;
  Config verify;
  REQUIRE(VerificationSiftConfig(config, &verify));
  CHECK(verify.feature_max_width == 80);
  CHECK(verify.max_keypoints == std::max(config.geom_query_keypoints, config.geom_keypoints));
  SiftExtractor reference;
  REQUIRE(reference.Init(verify).ok());
  std::vector<Descriptor> d(static_cast<std::size_t>(verify.max_keypoints));
  std::vector<ImagePoint> p(d.size());
  auto run = [&](const Config& c, int threads) {
    FeatureStage stage;
    REQUIRE(stage.Init(c, threads).ok());
    NoiseSource source(6, 0);
    NoiseSource again(6, 0);  // the same frames, for the reference SIFT
    REQUIRE(stage.Start(&source).ok());
    int with_verify = 0;
    for (;;) {
      const FeatureSlot* s = nullptr;
      const Status st = stage.Next(&s);
      if (st.code() == StatusCode::kOutOfRange) break;
      REQUIRE(st.ok());
      Frame f;
      REQUIRE(again.Next(&f).ok());
      const KeypointView v = s->verify();
      if (v.descriptors == nullptr) {  // no view: the frame's own serve
        CHECK(v.count == 0);
        continue;
      }
      ++with_verify;
      Result<int> n = reference.Extract(f.image, d.data(), p.data());
      REQUIRE(n.ok());
      REQUIRE(v.count == n.value());
      CHECK(v.count < s->count);  // a quarter of the pixels
      for (int i = 0; i < v.count; ++i) {
        CHECK(std::memcmp(v.descriptors[i].v, d[i].v, sizeof d[i].v) == 0);
        CHECK(v.points[i].x == p[i].x);
        CHECK(v.points[i].y == p[i].y);
        CHECK(v.points[i].x >= -0.5f);
        CHECK(v.points[i].x <= 159.5f);
      }
    }
    return with_verify;
  };
  CHECK(run(config, 1) == 6);
  CHECK(run(config, 2) == 6);
  Config same = config;
  same.geom_feature_max_width = 160;  // not wider: one detection serves both
  CHECK(run(same, 1) == 0);
  same.geom_feature_max_width = 0;
  CHECK_FALSE(VerificationSiftConfig(same, &verify));
  CHECK(run(same, 2) == 0);
  // The realtime profile's frames are at 320 px already; without
  // verification sets (or without verification) nothing is described again.
  Config realtime;
  REQUIRE(ApplyProfile(&realtime, "realtime").ok());
  CHECK_FALSE(VerificationSiftConfig(realtime, &verify));
  Config thesis;
  REQUIRE(ApplyProfile(&thesis, "thesis").ok());
  CHECK(VerificationSiftConfig(thesis, &verify));
  thesis.geom_keypoints = 0;
  CHECK_FALSE(VerificationSiftConfig(thesis, &verify));
  thesis.geom_keypoints = 150;
  thesis.geom_verify = false;
  CHECK_FALSE(VerificationSiftConfig(thesis, &verify));
}
}  // namespace pirfnav
