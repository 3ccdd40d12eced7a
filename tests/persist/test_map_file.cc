// The map file's format and the loader's refusals: every bad file gives
// its named error and leaves the PirfNav exactly as it was (its state
// saved before and after compares equal byte for byte).
#include <doctest/doctest.h>

#include <sys/stat.h>

#include <cstring>
#include <string>
#include <vector>

#include "persist_util.h"
#include "pirfnav/persist/byte_io.h"

namespace pirfnav::test {
namespace {

using persist::Crc32;
using persist::LoadLe16;
using persist::LoadLe32;
using persist::LoadLe64;
using persist::StoreLe16;
using persist::StoreLe32;
using persist::StoreLe64;

// Positions of the sections in a file without INDX (format version 3).
constexpr std::size_t kPirf = 4, kPscr = 5, kPpos = 6, kVset = 7, kVloc = 8, kWind = 10;

// A map of the synthetic route's first 80 frames (float store; the resume
// tests cover the compact one), and a PirfNav with another state to load
// into.
struct Fixture {
  Config config;
  std::string dir = TempDir();
  std::vector<std::uint8_t> map;     // the file
  PirfNav target;                    // holds a different, non-empty state
  std::vector<std::uint8_t> before;  // target's state
  MapFile file;

  // indexed: the PIRF index on, with forgetting and model update (a
  // store of 2,500 PIRFs) so that its tree is one re-insertion would not
  // give (the INDX section).
  explicit Fixture(bool indexed = false) {
    config.virtual_capacity = 60;
    config.max_keypoints = 200;
    if (indexed) {
      config.pirf_index = true;
      config.max_stored_pirfs = 2500;
      config.forget_policy = 1;
      config.model_update = true;
    }
    const Sequence seq = RouteSequence(indexed);
    PirfNav source;
    REQUIRE(source.Init(config).ok());
    std::vector<FrameResult> results;
    REQUIRE(Run(&source, seq, 0, 80, &results).ok());
    map = StateBytes(source, dir);
    REQUIRE(map.size() > 1000);
    REQUIRE(target.Init(config).ok());
    results.clear();
    REQUIRE(Run(&target, seq, 0, 23, &results).ok());
    before = StateBytes(target, dir);
  }

  // The status of loading bytes into target (no state check: for sweeps).
  Status Load(const std::vector<std::uint8_t>& bytes) {
    return file.LoadFromMemory(bytes.data(), bytes.size(), &target);
  }

  // Loads bytes into target; checks the error kind and that target is
  // unchanged. Returns the status code (the message in `message`).
  StatusCode Refused(const std::vector<std::uint8_t>& bytes, MapError expected) {
    const Status s = file.LoadFromMemory(bytes.data(), bytes.size(), &target);
    CHECK_FALSE(s.ok());
    CHECK_MESSAGE(file.last_error() == expected, "got '", MapErrorName(file.last_error()),
                  "': ", s.message());
    CHECK(StateBytes(target, dir) == before);
    message = s.message();
    return s.code();
  }
  std::string message;
};

}  // namespace

TEST_CASE("map file: header, sections in order, little-endian fields") {
  Fixture fx;
  const std::vector<std::uint8_t>& f = fx.map;
  CHECK(std::memcmp(f.data(), "PIRFNAVM", 8) == 0);
  CHECK(LoadLe32(f.data() + 8) == MapFile::kFormatVersion);
  // The marker 0x01020304 is stored least significant byte first.
  CHECK(f[12] == 0x04);
  CHECK(f[15] == 0x01);
  CHECK(LoadLe64(f.data() + 24) == f.size());
  std::string tags;
  for (const SectionAt& s : Sections(f)) tags += s.tag + " ";
  CHECK(tags == "CONF STAT LOCS LSTA PIRF PSCR PPOS VSET VLOC VSID WIND FGST TRCK ");
  // STAT: last frame 79, 80 frames processed.
  const SectionAt stat = Sections(f)[1];
  CHECK(static_cast<std::int32_t>(LoadLe32(f.data() + stat.payload)) == 79);
  CHECK(static_cast<std::int32_t>(LoadLe32(f.data() + stat.payload + 4)) == 80);
  // Loading it succeeds and replaces the target's state.
  REQUIRE(fx.file.LoadFromMemory(f.data(), f.size(), &fx.target).ok());
  CHECK(StateBytes(fx.target, fx.dir) == f);
  CHECK(fx.target.last_frame() == 79);
}

TEST_CASE("map file: truncated at every section boundary and at random offsets") {
  Fixture fx;
  std::vector<std::size_t> cuts = {0, 1, 7, 8, 20, 39, 40};
  for (const SectionAt& s : Sections(fx.map)) {
    for (std::size_t at : {s.header, s.header + 1, s.payload - 1, s.payload, s.payload + 1,
                           s.payload + s.bytes - 1}) {
      cuts.push_back(at);
    }
  }
  Rng rng(99);
  for (int i = 0; i < 60; ++i) cuts.push_back(rng.Below(static_cast<std::uint32_t>(fx.map.size())));
  cuts.push_back(fx.map.size() - 1);
  for (std::size_t cut : cuts) {
    CAPTURE(cut);
    const std::vector<std::uint8_t> part(fx.map.begin(), fx.map.begin() + static_cast<long>(cut));
    CHECK(fx.Refused(part, MapError::kTruncated) == StatusCode::kDataLoss);
  }
  // From a file too.
  const std::string path = fx.dir + "/cut.map";
  REQUIRE(WriteAll(path, std::vector<std::uint8_t>(fx.map.begin(), fx.map.end() - 100)));
  CHECK(fx.file.Load(path.c_str(), &fx.target).code() == StatusCode::kDataLoss);
  CHECK(fx.file.last_error() == MapError::kTruncated);
  CHECK(StateBytes(fx.target, fx.dir) == fx.before);
}

TEST_CASE("map file: a flipped byte in the header or in any section is a checksum error") {
  Fixture fx;
  std::vector<std::size_t> at = {8, 12, 16, 24, 33, 36};
  for (const SectionAt& s : Sections(fx.map)) {
    at.push_back(s.header);             // tag
    at.push_back(s.header + 9);         // length
    at.push_back(s.header + 22);        // header CRC
    at.push_back(s.payload);            // first payload byte
    at.push_back(s.payload + s.bytes / 2);
    at.push_back(s.payload + s.bytes - 1);
  }
  for (std::size_t i : at) {
    CAPTURE(i);
    std::vector<std::uint8_t> bad = fx.map;
    bad[i] ^= 0x20;
    fx.Refused(bad, MapError::kChecksum);
  }
}

TEST_CASE("map file: wrong magic, foreign versions, wrong endianness") {
  Fixture fx;
  {
    std::vector<std::uint8_t> bad = fx.map;
    bad[0] = 'X';
    CHECK(fx.Refused(bad, MapError::kBadMagic) == StatusCode::kInvalidArgument);
    const std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'};
    fx.Refused(text, MapError::kBadMagic);
  }
  {
    std::vector<std::uint8_t> bad = fx.map;
    StoreLe32(bad.data() + 8, MapFile::kFormatVersion + 1);
    FixHeaderCrc(&bad);
    CHECK(fx.Refused(bad, MapError::kVersion) == StatusCode::kFailedPrecondition);
    CHECK(fx.message.find("format version 4; this build reads versions 2-3") != std::string::npos);
  }
  {
    std::vector<std::uint8_t> bad = fx.map;
    StoreLe32(bad.data() + 12, 0x04030201u);  // a writer that stored its own order
    FixHeaderCrc(&bad);
    fx.Refused(bad, MapError::kEndianness);
  }
  for (const SectionAt& s : Sections(fx.map)) {
    CAPTURE(s.tag);
    std::vector<std::uint8_t> bad = fx.map;
    StoreLe16(bad.data() + s.header + 4, 9);  // a section version from the future
    FixSectionCrcs(&bad, s);
    fx.Refused(bad, MapError::kVersion);
  }
  {
    // A required section this build does not know ...
    std::vector<std::uint8_t> bad = fx.map;
    const SectionAt wind = Sections(bad)[kWind];
    REQUIRE(wind.tag == "WIND");
    bad[wind.header + 3] = 'X';
    FixSectionCrcs(&bad, wind);
    fx.Refused(bad, MapError::kVersion);
    // ... marked optional is skipped; then WIND is missing.
    StoreLe16(bad.data() + wind.header + 6, 1);
    FixSectionCrcs(&bad, wind);
    fx.Refused(bad, MapError::kMalformed);
  }
}

TEST_CASE("map file: an unknown optional section (a newer writer's) is skipped") {
  Fixture fx;
  std::vector<std::uint8_t> f = fx.map;
  // Append a section "ZZZZ" v1, optional, 5 payload bytes.
  std::vector<std::uint8_t> extra(24 + 5, 0xAB);
  const std::uint8_t payload[5] = {1, 2, 3, 4, 5};
  std::memcpy(extra.data() + 24, payload, 5);
  persist::EncodeSectionHeader(0x5a5a5a5au, 1, 1, 5, Crc32(0, payload, 5), extra.data());
  f.insert(f.end(), extra.begin(), extra.end());
  StoreLe32(f.data() + 16, LoadLe32(f.data() + 16) + 1);
  StoreLe64(f.data() + 24, f.size());
  FixHeaderCrc(&f);
  const Status s = fx.file.LoadFromMemory(f.data(), f.size(), &fx.target);
  REQUIRE_MESSAGE(s.ok(), s.message());
  CHECK(StateBytes(fx.target, fx.dir) == fx.map);
}

TEST_CASE("map file: saved with another config") {
  Fixture fx;
  Config other = fx.config;
  other.tau2 = 2.5;
  PirfNav nav;
  REQUIRE(nav.Init(other).ok());
  const std::vector<std::uint8_t> empty = StateBytes(nav, fx.dir);
  Status s = fx.file.LoadFromMemory(fx.map.data(), fx.map.size(), &nav);
  CHECK(fx.file.last_error() == MapError::kConfigMismatch);
  CHECK(s.code() == StatusCode::kFailedPrecondition);
  CHECK(std::strstr(s.message(), "config.tau2 is 3.1") != nullptr);
  CHECK(StateBytes(nav, fx.dir) == empty);

  Config capacity = fx.config;
  capacity.max_locations = 999;
  PirfNav small;
  REQUIRE(small.Init(capacity).ok());
  s = fx.file.LoadFromMemory(fx.map.data(), fx.map.size(), &small);
  CHECK(fx.file.last_error() == MapError::kConfigMismatch);
  CHECK(std::strstr(s.message(), "max_locations") != nullptr);
}

TEST_CASE("map file: consistent checksums, inconsistent content") {
  Fixture fx;
  const std::vector<SectionAt> sec = Sections(fx.map);
  REQUIRE(sec.size() == 13);
  CHECK(sec[kPpos].tag == "PPOS");
  CHECK(sec[kVset].tag == "VSET");
  CHECK(sec[kWind].tag == "WIND");
  auto patched = [&](int section, std::size_t offset, std::uint32_t value) {
    std::vector<std::uint8_t> bad = fx.map;
    StoreLe32(bad.data() + sec[static_cast<std::size_t>(section)].payload + offset, value);
    FixSectionCrcs(&bad, sec[static_cast<std::size_t>(section)]);
    return bad;
  };
  fx.Refused(patched(1, 0, 0xfffffff0u), MapError::kMalformed);  // STAT: last frame -16
  fx.Refused(patched(1, 8, 40), MapError::kMalformed);          // STAT: window 40
  fx.Refused(patched(2, 0, 1u << 30), MapError::kMalformed);    // LOCS: count
  fx.Refused(patched(2, 4, 5000), MapError::kMalformed);        // LOCS: frame after the last
  fx.Refused(patched(3, 0, 3), MapError::kMalformed);           // LSTA: record count
  fx.Refused(patched(3, 4, 0), MapError::kMalformed);           // LSTA: next ordinal
  fx.Refused(patched(4, 4, 7), MapError::kMalformed);           // PIRF: count
  fx.Refused(patched(5, 0, 7), MapError::kMalformed);           // PSCR: count
  fx.Refused(patched(6, 0, 7), MapError::kMalformed);           // PPOS: count
  fx.Refused(patched(7, 0, 7), MapError::kMalformed);           // VSET: set count
  fx.Refused(patched(7, 4, 1u << 30), MapError::kMalformed);    // VSET: above capacity
  fx.Refused(patched(8, 0, 61), MapError::kMalformed);          // VLOC: above capacity
  fx.Refused(patched(9, 4, 1u << 31), MapError::kMalformed);    // VSID: id past the store
  fx.Refused(patched(10, 4, 9), MapError::kMalformed);          // WIND: more than window_max
  fx.Refused(patched(12, 8, 5000), MapError::kMalformed);       // TRCK: head after the last frame
  fx.Refused(patched(12, 12, 0), MapError::kMalformed);         // TRCK: a span of no frame
  {
    // WIND: the newest frame's first link points past the frame before it.
    const std::vector<std::uint8_t>& f = fx.map;
    std::size_t pos = sec[kWind].payload + 8;
    const std::uint32_t frames = LoadLe32(f.data() + sec[kWind].payload + 4);
    REQUIRE(frames >= 2);
    std::uint32_t count = 0;
    for (std::uint32_t k = 0; k < frames; ++k) {
      count = LoadLe32(f.data() + pos + 4);
      if (k + 1 == frames) break;
      pos += 8 + count * (512 + 4 + 4) + (k == 0 ? count : 0);
    }
    REQUIRE(count > 0);
    const std::size_t link = pos + 8 + count * 512 - sec[kWind].payload;
    fx.Refused(patched(kWind, link, 100000), MapError::kMalformed);
  }
  {
    // Bytes after the end the header gives.
    std::vector<std::uint8_t> bad = fx.map;
    bad.push_back(0);
    fx.Refused(bad, MapError::kMalformed);
  }
  {
    // A NaN or a component outside [-1, 1] (the fuzzer's 9.23e30 overflowed
    // Quantise's int conversion) in the stored PIRFs, in M_0 or in the
    // window is refused, not searched.
    // NaN, ~9.2e30, 1.5:
    for (const std::uint32_t bits : {0x7fc00000u, 0x72e90000u, 0x3fc00000u}) {
      CAPTURE(bits);
      for (std::size_t section : {kPirf, kVloc, kWind}) {
        CAPTURE(section);
        std::vector<std::uint8_t> bad = fx.map;
        const SectionAt at = Sections(bad)[section];
        // Past the section's counts (VLOC: and its frames), in its first
        // descriptor.
        const std::size_t offset =
            section == kPirf   ? 8
            : section == kVloc ? 28 + 4 * LoadLe32(bad.data() + at.payload)
                               : 16;
        StoreLe32(bad.data() + at.payload + offset + 4 * 77, bits);
        FixSectionCrcs(&bad, at);
        fx.Refused(bad, MapError::kMalformed);
      }
    }
  }
}

// The file f with section s's payload replaced by `payload` (lengths, CRCs
// and the file size made right).
std::vector<std::uint8_t> WithPayload(const std::vector<std::uint8_t>& f, const SectionAt& s,
                                      const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> out(f.begin(), f.begin() + static_cast<long>(s.payload));
  out.insert(out.end(), payload.begin(), payload.end());
  out.insert(out.end(), f.begin() + static_cast<long>(s.payload + s.bytes), f.end());
  SectionAt changed = s;
  changed.bytes = payload.size();
  StoreLe64(out.data() + s.header + 8, payload.size());
  FixSectionCrcs(&out, changed);
  StoreLe64(out.data() + 24, out.size());
  FixHeaderCrc(&out);
  return out;
}

// The file f without section s (the section count, file size and header
// CRC made right).
std::vector<std::uint8_t> WithoutSection(const std::vector<std::uint8_t>& f, const SectionAt& s) {
  std::vector<std::uint8_t> out(f.begin(), f.begin() + static_cast<long>(s.header));
  out.insert(out.end(), f.begin() + static_cast<long>(s.payload + s.bytes), f.end());
  StoreLe32(out.data() + 16, LoadLe32(out.data() + 16) - 1);
  StoreLe64(out.data() + 24, out.size());
  FixHeaderCrc(&out);
  return out;
}

TEST_CASE("map file: keypoint positions (PPOS) load bit-identical, known and unknown") {
  // Float store; then the PIRF index with forgetting (Compact moves the
  // positions) and model update (MergeInto: merged PIRFs have none).
  for (bool reshaped : {false, true}) {
    CAPTURE(reshaped);
    Config config;
    config.virtual_capacity = 60;
    config.max_keypoints = 200;
    if (reshaped) {
      config.pirf_index = true;
      config.max_stored_pirfs = 2500;
      config.forget_policy = 1;
      config.model_update = true;
    }
    const Sequence seq = RouteSequence(reshaped);
    PirfNav source;
    REQUIRE(source.Init(config).ok());
    std::vector<FrameResult> results;
    REQUIRE(Run(&source, seq, 0, static_cast<int>(seq.size()), &results).ok());
    const LocationMap& map = source.map();
    const std::uint32_t n = map.stored_pirfs();
    int known = 0, merged = 0, closures = 0;
    for (std::uint32_t i = 0; i < n; ++i) known += map.points()[i].known();
    for (const FrameResult& r : results) {
      merged += r.merged_pirfs;
      closures += r.decision == Decision::kLoopClosure;
    }
    MESSAGE(n << " PIRFs stored, " << known << " at known positions; " << closures
              << " loop closures, " << merged << " PIRFs merged, "
              << source.forgetting().events() << " forgetting events");
    CHECK(known > 0);
    CHECK(static_cast<std::uint32_t>(known) < n);  // unknown ones too
    if (reshaped) {
      CHECK(source.forgetting().events() > 0);
      CHECK(merged > 0);
    }
    // A known position is one of the keypoints of the location's source
    // frame (Compact and MergeInto kept each with its PIRF).
    int misplaced = 0;
    for (int l = 0; l < map.size(); ++l) {
      const Location& loc = map.location(l);
      const FrameFeatures& frame = seq[static_cast<std::size_t>(loc.source_frame)];
      for (std::uint32_t k = 0; k < loc.n_pirf; ++k) {
        const StoredPoint p = map.points()[loc.first_pirf + k];
        if (!p.known()) continue;
        bool found = false;
        for (const ImagePoint& q : frame.points) {
          const StoredPoint s = StoredPoint::From(q);
          found |= s.x == p.x && s.y == p.y;
        }
        misplaced += !found;
      }
    }
    CHECK(misplaced == 0);

    const std::string dir = TempDir();
    const std::vector<std::uint8_t> bytes = StateBytes(source, dir);
    REQUIRE(!bytes.empty());
    // PPOS: the count, then x, y of each stored PIRF, little-endian.
    const std::vector<SectionAt> sections = Sections(bytes);
    const SectionAt ppos = sections[kPpos];
    REQUIRE(ppos.tag == "PPOS");
    REQUIRE(ppos.bytes == 4 + 4 * static_cast<std::size_t>(n));
    CHECK(LoadLe32(bytes.data() + ppos.payload) == n);
    int differing = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint8_t* e = bytes.data() + ppos.payload + 4 + 4 * i;
      differing += LoadLe16(e) != map.points()[i].x || LoadLe16(e + 2) != map.points()[i].y;
    }
    CHECK(differing == 0);

    // Loaded into a PirfNav that held another map: the very positions.
    PirfNav target;
    REQUIRE(target.Init(config).ok());
    std::vector<FrameResult> other;
    REQUIRE(Run(&target, seq, 0, 31, &other).ok());
    MapFile file;
    const Status s = file.LoadFromMemory(bytes.data(), bytes.size(), &target);
    REQUIRE_MESSAGE(s.ok(), s.message());
    REQUIRE(target.map().stored_pirfs() == n);
    CHECK(std::memcmp(target.map().points(), map.points(), n * sizeof(StoredPoint)) == 0);
    CHECK(StateBytes(target, dir) == bytes);
  }
}

TEST_CASE("map file: any PPOS value loads as it is (unknown, limits, half unknown)") {
  Fixture fx;
  const SectionAt ppos = Sections(fx.map)[kPpos];
  REQUIRE(ppos.tag == "PPOS");
  const std::uint32_t n = LoadLe32(fx.map.data() + ppos.payload);
  REQUIRE(n >= 6);
  const std::uint16_t values[6][2] = {{0, 0},           {0xfffe, 0xfffe}, {0xffff, 0xffff},
                                      {0x1234, 0xffff}, {0xffff, 0x0001}, {0x8001, 0x7ffe}};
  std::vector<std::uint8_t> f = fx.map;
  const std::size_t first = n - 6;  // the last six entries
  for (std::size_t k = 0; k < 6; ++k) {
    StoreLe16(f.data() + ppos.payload + 4 + 4 * (first + k), values[k][0]);
    StoreLe16(f.data() + ppos.payload + 4 + 4 * (first + k) + 2, values[k][1]);
  }
  FixSectionCrcs(&f, ppos);
  const Status s = fx.Load(f);
  REQUIRE_MESSAGE(s.ok(), s.message());
  const StoredPoint* p = fx.target.map().points();
  for (std::size_t k = 0; k < 6; ++k) {
    CAPTURE(k);
    CHECK(p[first + k].x == values[k][0]);
    CHECK(p[first + k].y == values[k][1]);
  }
  CHECK(p[first + 2].known() == false);
  CHECK(p[first + 3].known() == false);
  CHECK(p[first + 5].known() == true);
  CHECK(StateBytes(fx.target, fx.dir) == f);
}

TEST_CASE("map file: a version-1 file (before PPOS) is refused by its version, named") {
  Fixture fx;
  const std::string want =
      "format version 1 (written before keypoint positions were stored, which geometric "
      "verification needs); this build reads version 3: rebuild the map from its frames";
  // This build's file with the version field set to 1 (the header CRC made
  // right, so the version, not the CRC, refuses it) ...
  std::vector<std::uint8_t> v1 = fx.map;
  StoreLe32(v1.data() + 8, 1);
  StoreLe32(v1.data() + 36, Crc32(0, v1.data(), 36));
  CHECK(fx.Refused(v1, MapError::kVersion) == StatusCode::kFailedPrecondition);
  CHECK_MESSAGE(fx.message.find(want) != std::string::npos, fx.message);
  CHECK(fx.message.find("unsupported version") != std::string::npos);
  // ... and laid out as version 1 was (no PPOS): the version, not the
  // missing section, is what it is refused for.
  std::vector<std::uint8_t> old = WithoutSection(fx.map, Sections(fx.map)[kPpos]);
  StoreLe32(old.data() + 8, 1);
  FixHeaderCrc(&old);
  CHECK(fx.Refused(old, MapError::kVersion) == StatusCode::kFailedPrecondition);
  CHECK_MESSAGE(fx.message.find(want) != std::string::npos, fx.message);
  // From a file too.
  const std::string path = fx.dir + "/v1.map";
  REQUIRE(WriteAll(path, old));
  const Status s = fx.file.Load(path.c_str(), &fx.target);
  CHECK(s.code() == StatusCode::kFailedPrecondition);
  CHECK(fx.file.last_error() == MapError::kVersion);
  CHECK(std::strstr(s.message(), want.c_str()) != nullptr);
  CHECK(StateBytes(fx.target, fx.dir) == fx.before);
  // Other versions keep their message; version 0 too.
  std::vector<std::uint8_t> v0 = fx.map;
  StoreLe32(v0.data() + 8, 0);
  FixHeaderCrc(&v0);
  fx.Refused(v0, MapError::kVersion);
  CHECK(fx.message.find("format version 0; this build reads versions 2-3") != std::string::npos);
  // The version-3 file itself still loads.
  REQUIRE(fx.Load(fx.map).ok());
  CHECK(StateBytes(fx.target, fx.dir) == fx.map);
}

TEST_CASE("map file: verification sets (VSET) load bit-identical, and a version-2 map loads without them") {
  Fixture fx;
  // The fixture's config keeps sets (geom_keypoints, default), and its
  // locations were made from frames with positions: the sets are there.
  const SectionAt vset = Sections(fx.map)[kVset];
  REQUIRE(vset.tag == "VSET");
  const std::uint32_t n = LoadLe32(fx.map.data() + vset.payload);
  const std::uint32_t total = LoadLe32(fx.map.data() + vset.payload + 4);
  REQUIRE(n > 0);
  REQUIRE(total > 0);
  {
    // A set count that does not add up is refused, the state unchanged.
    std::vector<std::uint8_t> bad = fx.map;
    StoreLe16(bad.data() + vset.payload + 8, static_cast<std::uint16_t>(
                                                 LoadLe16(bad.data() + vset.payload + 8) + 1));
    FixSectionCrcs(&bad, vset);
    fx.Refused(bad, MapError::kMalformed);
    CHECK(fx.message.find("VSET") != std::string::npos);
  }
  // Version 3 requires VSET ...
  std::vector<std::uint8_t> v2 = WithoutSection(fx.map, vset);
  fx.Refused(v2, MapError::kMalformed);
  CHECK(fx.message.find("section VSET missing") != std::string::npos);
  // (Refused checks that the target kept its state.) The file itself loads.
  REQUIRE(fx.Load(fx.map).ok());
  const VerificationSets& sets = fx.target.map().sets();
  CHECK(sets.size() == static_cast<int>(n));
  CHECK(sets.stored() == total);
  CHECK(StateBytes(fx.target, fx.dir) == fx.map);
  // The fixture's first frame was a bad image (no window yet): its
  // keypoints are location 0's second view.
  CHECK(sets.second_frame(0) == 0);
  CHECK(sets.second_count(0) > 0);
  CHECK(sets.own_count(0) > 0);
  // ... and a version-2 file (written before the sets) loads with every set
  // empty: its locations are verified on their PIRFs, as when it was written.
  StoreLe32(v2.data() + 8, 2);
  FixHeaderCrc(&v2);
  const Status s = fx.Load(v2);
  REQUIRE_MESSAGE(s.ok(), s.message());
  CHECK(fx.target.map().size() == static_cast<int>(n));
  CHECK(fx.target.map().sets().size() == static_cast<int>(n));
  CHECK(fx.target.map().sets().stored() == 0u);
}

TEST_CASE("map file: VSET keeps second views and the held view, and a version-1 VSET loads without them") {
  Fixture fx;
  const SectionAt vset = Sections(fx.map)[kVset];
  REQUIRE(vset.tag == "VSET");
  REQUIRE(LoadLe16(fx.map.data() + vset.header + 4) == 2);
  const std::uint8_t* p = fx.map.data() + vset.payload;
  const std::uint32_t n = LoadLe32(p);
  const std::uint32_t total = LoadLe32(p + 4);
  const std::size_t records = 8, codes = records + 8 * n, points = codes + 128 * total,
                    held = points + 4 * total;
  REQUIRE(LoadLe16(p + records + 2) > 0);  // location 0: frame 0's view (above)
  const std::vector<std::uint8_t> payload(p, p + vset.bytes);
  auto refused = [&](std::vector<std::uint8_t> bad, const char* what) {
    CAPTURE(what);
    fx.Refused(WithPayload(fx.map, vset, bad), MapError::kMalformed);
    CHECK(fx.message.find("VSET") != std::string::npos);
  };
  {
    // A second view as large as its set (no own view), or from a frame
    // after the last one, is refused.
    std::vector<std::uint8_t> bad = payload;
    StoreLe16(bad.data() + records + 2, LoadLe16(bad.data() + records));
    refused(bad, "no own view");
    bad = payload;
    StoreLe32(bad.data() + records + 4, 1000000);
    refused(bad, "second view from the future");
  }
  {
    // A held view larger than this config holds.
    REQUIRE(held + 6 <= payload.size());
    std::vector<std::uint8_t> bad = payload;
    StoreLe16(bad.data() + held, static_cast<std::uint16_t>(fx.config.geom_keypoints + 1));
    refused(bad, "held view too large");
  }
  // A version-1 VSET (u16 counts only, no held view) loads, each set one
  // view of the keypoints it lists.
  std::vector<std::uint8_t> v1(p, p + records);
  for (std::uint32_t i = 0; i < n; ++i) {
    v1.push_back(p[records + 8 * i]);
    v1.push_back(p[records + 8 * i + 1]);
  }
  v1.insert(v1.end(), p + codes, p + held);
  std::vector<std::uint8_t> old = WithPayload(fx.map, vset, v1);
  const SectionAt at = Sections(old)[kVset];
  StoreLe16(old.data() + at.header + 4, 1);
  FixSectionCrcs(&old, at);
  const Status s = fx.Load(old);
  REQUIRE_MESSAGE(s.ok(), s.message());
  const VerificationSets& sets = fx.target.map().sets();
  CHECK(sets.size() == static_cast<int>(n));
  CHECK(sets.stored() == total);
  CHECK(sets.second_count(0) == 0);
  CHECK(sets.second_frame(0) == -1);
  CHECK(sets.held_count() == 0);
}

TEST_CASE("map file: a PPOS count other than the PIRF count, or no PPOS, is refused") {
  Fixture fx;
  const SectionAt ppos = Sections(fx.map)[kPpos];
  REQUIRE(ppos.tag == "PPOS");
  const std::uint32_t n = LoadLe32(fx.map.data() + ppos.payload);
  const std::vector<std::uint8_t> payload(fx.map.begin() + static_cast<long>(ppos.payload),
                                          fx.map.begin() + static_cast<long>(ppos.payload + ppos.bytes));
  // Count and entries consistent with each other, one fewer / one more
  // than the PIRFs: refused by the count, by name.
  {
    std::vector<std::uint8_t> fewer(payload.begin(), payload.end() - 4);
    StoreLe32(fewer.data(), n - 1);
    CHECK(fx.Refused(WithPayload(fx.map, ppos, fewer), MapError::kMalformed) ==
          StatusCode::kDataLoss);
    CHECK_MESSAGE(fx.message.find("section PPOS: " + std::to_string(n - 1) + " positions for " +
                                  std::to_string(n) + " PIRFs") != std::string::npos,
                  fx.message);
  }
  {
    std::vector<std::uint8_t> more = payload;
    for (int i = 0; i < 4; ++i) more.push_back(0x11);
    StoreLe32(more.data(), n + 1);
    fx.Refused(WithPayload(fx.map, ppos, more), MapError::kMalformed);
    CHECK(fx.message.find("section PPOS") != std::string::npos);
  }
  {
    // Zero positions for a map with PIRFs; and a count the payload does
    // not hold.
    fx.Refused(WithPayload(fx.map, ppos, {0, 0, 0, 0}), MapError::kMalformed);
    std::vector<std::uint8_t> big = payload;
    StoreLe32(big.data(), 0xffffffffu);
    fx.Refused(WithPayload(fx.map, ppos, big), MapError::kMalformed);
  }
  {
    // The right count, the payload cut short or too long.
    std::vector<std::uint8_t> cut(payload.begin(), payload.end() - 2);
    fx.Refused(WithPayload(fx.map, ppos, cut), MapError::kMalformed);
    CHECK(fx.message.find("ends early") != std::string::npos);
    std::vector<std::uint8_t> longer = payload;
    longer.push_back(0);
    fx.Refused(WithPayload(fx.map, ppos, longer), MapError::kMalformed);
  }
  // No PPOS in a version-2 file: the section is required.
  fx.Refused(WithoutSection(fx.map, ppos), MapError::kMalformed);
  CHECK(fx.message.find("section PPOS missing") != std::string::npos);
}

// Offsets of the INDX payload's parts (FORMAT.md), found by walking it.
struct IndxLayout {
  std::size_t at = 0;          // payload start
  std::uint32_t leaf_slots = 0, node_slots = 0, leaves = 0, nodes = 0;
  std::size_t free_stacks = 0;  // leaf free stack, then the node one
  std::size_t levels = 0;
  std::size_t records = 0;      // leaf records, then node records
  std::vector<std::size_t> centroids;  // 128 bytes each: any value is valid
  std::size_t end = 0;
};

IndxLayout WalkIndx(const std::vector<std::uint8_t>& f, const SectionAt& s) {
  IndxLayout x;
  x.at = s.payload;
  const std::uint8_t* p = f.data() + s.payload;
  x.leaf_slots = LoadLe32(p + 12);
  x.node_slots = LoadLe32(p + 16);
  x.leaves = LoadLe32(p + 28);
  x.nodes = LoadLe32(p + 32);
  x.free_stacks = s.payload + 44;
  x.levels = x.free_stacks + 4 * ((x.leaf_slots - x.leaves) + (x.node_slots - x.nodes));
  x.records = x.levels + x.node_slots;
  std::size_t pos = x.records;
  for (std::uint32_t i = 0; i < x.leaves; ++i) {
    const std::uint16_t count = LoadLe16(f.data() + pos);
    x.centroids.push_back(pos + 2);
    pos += 2 + 128 + 4u * count;
  }
  for (std::uint32_t i = 0; i < x.nodes; ++i) {
    const std::uint8_t count = f[pos];
    x.centroids.push_back(pos + 1);
    pos += 1 + 128 + 4u * count;
  }
  x.end = pos;
  return x;
}

TEST_CASE("map file: INDX holds the index tree, a map without it rebuilds the index") {
  Fixture fx(true);
  const std::vector<SectionAt> sections = Sections(fx.map);
  std::string tags;
  for (const SectionAt& s : sections) tags += s.tag + " ";
  CHECK(tags == "CONF STAT LOCS LSTA PIRF PSCR PPOS VSET VLOC VSID WIND FGST TRCK INDX ");
  const SectionAt indx = sections.back();
  const IndxLayout x = WalkIndx(fx.map, indx);
  CHECK(x.end == indx.payload + indx.bytes);  // the layout FORMAT.md gives
  MESSAGE("INDX: " << indx.bytes + 24 << " bytes of the map's " << fx.map.size() << " ("
          << x.leaves << " leaves, " << x.nodes << " internal nodes)");
  REQUIRE(fx.Load(fx.map).ok());
  CHECK(StateBytes(fx.target, fx.dir) == fx.map);
  CHECK(fx.target.map().index()->Verify());

  // Without INDX (an older file): loads, the index rebuilt from the store.
  std::vector<std::uint8_t> old(fx.map.begin(), fx.map.begin() + static_cast<long>(indx.header));
  StoreLe32(old.data() + 16, static_cast<std::uint32_t>(sections.size() - 1));
  StoreLe64(old.data() + 24, old.size());
  FixHeaderCrc(&old);
  REQUIRE(fx.Load(old).ok());
  CHECK(fx.target.map().index()->Verify());
  CHECK(fx.target.map().index()->size() == static_cast<int>(fx.target.map().stored_pirfs()));
}

TEST_CASE("map file: a corrupted INDX (checksums fixed up) is refused by the tree check") {
  Fixture fx(true);
  const SectionAt indx = Sections(fx.map).back();
  REQUIRE(indx.tag == "INDX");
  const IndxLayout x = WalkIndx(fx.map, indx);
  auto corrupt = [&](std::size_t at, std::uint8_t mask) {
    std::vector<std::uint8_t> bad = fx.map;
    bad[at] ^= mask;
    FixSectionCrcs(&bad, indx);
    return bad;
  };
  // Named cases, the state checked after each.
  fx.Refused(corrupt(x.at + 20, 1), MapError::kMalformed);      // ids held
  fx.Refused(corrupt(x.at + 24, 0x80), MapError::kMalformed);   // root out of range
  fx.Refused(corrupt(x.at + 4, 2), MapError::kConfigMismatch);  // another leaf capacity
  fx.Refused(corrupt(x.levels + LoadLe32(fx.map.data() + x.at + 24), 1),
             MapError::kMalformed);                              // the root's level
  fx.Refused(corrupt(x.records + 2 + 128, 1), MapError::kMalformed);  // a leaf's first id

  // Sweep: every byte that is not a centroid or the fallback counter
  // (values any bit pattern of which is valid) is structural; flipping
  // any bit of it must be refused. One bit per byte, rotating.
  std::vector<std::uint8_t> free_byte(fx.map.size(), 0);
  for (std::size_t c : x.centroids) std::fill(free_byte.begin() + static_cast<long>(c),
                                              free_byte.begin() + static_cast<long>(c + 128), 1);
  std::fill(free_byte.begin() + static_cast<long>(x.at + 36),
            free_byte.begin() + static_cast<long>(x.at + 44), 1);
  int tried = 0, accepted = 0;
  // One copy of the file, each flip made and undone in place (a copy per
  // flip, thousands of multi-megabyte buffers, was most of this case's time
  // under ASan).
  std::vector<std::uint8_t> bad = fx.map;
  for (std::size_t at = x.at; at < x.end; ++at) {
    if (free_byte[at]) continue;
    const auto mask = static_cast<std::uint8_t>(1u << (at % 8));
    bad[at] ^= mask;
    FixSectionCrcs(&bad, indx);
    const Status s = fx.Load(bad);
    bad[at] ^= mask;
    ++tried;
    if (s.ok()) {
      if (++accepted <= 5) MESSAGE("accepted a flip at INDX byte " << at - x.at);
      REQUIRE(fx.Load(fx.before).ok());  // back to the state the refusals compare to
    } else {
      CHECK((fx.file.last_error() == MapError::kMalformed ||
             fx.file.last_error() == MapError::kConfigMismatch));
    }
  }
  MESSAGE(tried << " structural bytes flipped, " << accepted << " accepted");
  CHECK(accepted == 0);
  CHECK(StateBytes(fx.target, fx.dir) == fx.before);

  // Truncated: the file cut inside INDX, and INDX's payload shortened
  // consistently (header and CRCs right): both refused.
  std::vector<std::uint8_t> cut(fx.map.begin(),
                                fx.map.begin() + static_cast<long>(indx.payload + indx.bytes / 2));
  fx.Refused(cut, MapError::kTruncated);
  for (std::size_t keep : {std::size_t{0}, std::size_t{43}, x.records - x.at, indx.bytes - 1}) {
    CAPTURE(keep);
    std::vector<std::uint8_t> shortened(
        fx.map.begin(), fx.map.begin() + static_cast<long>(indx.payload + keep));
    SectionAt s = indx;
    s.bytes = keep;
    StoreLe64(shortened.data() + indx.header + 8, keep);
    FixSectionCrcs(&shortened, s);
    StoreLe64(shortened.data() + 24, shortened.size());
    FixHeaderCrc(&shortened);
    fx.Refused(shortened, MapError::kMalformed);
  }
}

TEST_CASE("map file: load and save before Init, missing file") {
  PirfNav nav;
  MapFile file;
  const std::vector<std::uint8_t> bytes(64, 0);
  CHECK(file.LoadFromMemory(bytes.data(), bytes.size(), &nav).code() ==
        StatusCode::kFailedPrecondition);
  CHECK(file.last_error() == MapError::kNotInitialised);
  CHECK(file.Save(nav, "/tmp/never.map").code() == StatusCode::kFailedPrecondition);
  REQUIRE(nav.Init(Config{}).ok());
  CHECK(file.Load("/nonexistent/dir/x.map", &nav).code() == StatusCode::kNotFound);
  CHECK(file.last_error() == MapError::kIo);
}

TEST_CASE("map file: save replaces the old map whole, a failed save leaves it") {
  Fixture fx;
  const std::string path = fx.dir + "/atomic.map";
  REQUIRE(WriteAll(path, fx.map));
  // A save into a folder that does not exist fails before touching anything.
  CHECK(fx.file.Save(fx.target, (fx.dir + "/missing/atomic.map").c_str()).code() ==
        StatusCode::kInternal);
  CHECK(fx.file.last_error() == MapError::kIo);
  // A rename that fails (the path is a non-empty folder) removes the temp file.
  const std::string folder = fx.dir + "/folder";
  REQUIRE(::mkdir(folder.c_str(), 0755) == 0);
  REQUIRE(WriteAll(folder + "/x", {1}));
  CHECK_FALSE(fx.file.Save(fx.target, folder.c_str()).ok());
  struct stat st;
  CHECK(::stat((folder + ".tmp").c_str(), &st) != 0);
  CHECK(ReadAll(path) == fx.map);
  // A good save replaces it, and leaves no temp file.
  REQUIRE(fx.file.Save(fx.target, path.c_str()).ok());
  CHECK(ReadAll(path) == fx.before);
  CHECK(fx.file.stats().bytes == fx.before.size());
  CHECK(::stat((path + ".tmp").c_str(), &st) != 0);
}

}  // namespace pirfnav::test
