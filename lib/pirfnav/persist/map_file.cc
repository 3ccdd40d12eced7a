#include "pirfnav/persist/map_file.h"

#include "pirfnav/persist/index_section.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pirfnav {
namespace {

using namespace persist;

constexpr std::uint8_t kMagic[8] = {'P', 'I', 'R', 'F', 'N', 'A', 'V', 'M'};
constexpr std::uint32_t kEndianMarker = 0x01020304u;
constexpr std::size_t kHeaderBytes = 40;
constexpr std::uint32_t kMaxSections = 64;
constexpr std::uint16_t kSectionOptional = 1;  // readers that do not know the tag skip it

constexpr std::uint32_t Tag(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[0])) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[3])) << 24;
}

// The sections, in file order. A new kind of state is a new entry here
// (a new tag; kSectionOptional if older readers may ignore it), a change
// of an existing payload a new version of its section.
enum Section {
  kConf, kStat, kLocs, kLsta, kPirf, kPscr, kPpos, kVset, kVloc, kVsid, kWind, kFgst,
  kTrck, kIndx, kSectionCount
};
// TRCK (the track's head, geom_track_max_stay) is optional: without it
// (older files) the head is the last frame's location, reached then.
// Forgetting (map/forgetting.h) added LSTA, PSCR, VSID (needed to resume
// exactly: required) and FGST (counters for reports only: optional).
// INDX (the PIRF index's tree, written when pirf_index is on) is optional:
// without it the loader rebuilds the index by re-insertion (older files;
// exact unless forgetting or model update reshaped the tree).
// Format version 2 added PPOS (each stored PIRF's keypoint position, for
// geometric verification): required, and version-1 files are refused.
// Format version 3 added VSET (each location's verification set, for
// verification on the frame's own keypoints): required in version 3;
// version-2 files load with every set empty (their locations are verified
// on their PIRFs, as when they were written). VSET version 2 added each
// set's second view (a bad image's keypoints) and the held view; version-1
// sections load with neither.
struct SectionSpec {
  std::uint32_t tag;
  std::uint16_t version;  // the version this build writes and the highest it reads
  std::uint16_t flags;    // as written (kSectionOptional)
  const char* name;
};
constexpr SectionSpec kSections[kSectionCount] = {
    {Tag("CONF"), 1, 0, "CONF"}, {Tag("STAT"), 1, 0, "STAT"},
    {Tag("LOCS"), 1, 0, "LOCS"}, {Tag("LSTA"), 1, 0, "LSTA"},
    {Tag("PIRF"), 1, 0, "PIRF"}, {Tag("PSCR"), 1, 0, "PSCR"},
    {Tag("PPOS"), 1, 0, "PPOS"}, {Tag("VSET"), 2, 0, "VSET"},
    {Tag("VLOC"), 1, 0, "VLOC"}, {Tag("VSID"), 1, 0, "VSID"},
    {Tag("WIND"), 1, 0, "WIND"}, {Tag("FGST"), 1, kSectionOptional, "FGST"},
    {Tag("TRCK"), 1, kSectionOptional, "TRCK"}, {Tag("INDX"), 1, kSectionOptional, "INDX"},
};

// ---- the config, field by field ----
enum FieldType : std::uint8_t { kFieldInt = 0, kFieldDouble = 1, kFieldBool = 2 };
std::uint8_t TypeOf(const int*) { return kFieldInt; }
std::uint8_t TypeOf(const double*) { return kFieldDouble; }
std::uint8_t TypeOf(const bool*) { return kFieldBool; }
std::uint64_t Encode(int v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v)); }
std::uint64_t Encode(double v) { return std::bit_cast<std::uint64_t>(v); }
std::uint64_t Encode(bool v) { return v ? 1u : 0u; }

struct FieldView {
  const char* name;
  std::uint8_t type;
  std::uint64_t value;
  std::uint64_t default_value;
};
#define PIRFNAV_COUNT_FIELD(type, name, def, lo, hi, stage, help) +1
constexpr int kFieldCount = 0 PIRFNAV_CONFIG_FIELDS(PIRFNAV_COUNT_FIELD);
#undef PIRFNAV_COUNT_FIELD

void CollectFields(const Config& c, FieldView* out) {
  const Config d;
  int n = 0;
#define PIRFNAV_VIEW_FIELD(type, name, def, lo, hi, stage, help) \
  out[n++] = FieldView{#name, TypeOf(&c.name), Encode(c.name), Encode(d.name)};
  PIRFNAV_CONFIG_FIELDS(PIRFNAV_VIEW_FIELD)
#undef PIRFNAV_VIEW_FIELD
}

void FormatValue(std::uint8_t type, std::uint64_t v, char* out, std::size_t n) {
  if (type == kFieldDouble) {
    // The shortest of %.15g / %.17g that reads back as the same double.
    const double d = std::bit_cast<double>(v);
    std::snprintf(out, n, "%.15g", d);
    if (std::strtod(out, nullptr) != d) std::snprintf(out, n, "%.17g", d);
  } else if (type == kFieldBool) {
    std::snprintf(out, n, "%s", v ? "true" : "false");
  } else {
    std::snprintf(out, n, "%lld", static_cast<long long>(v));
  }
}

StatusCode CodeOf(MapError e) {
  switch (e) {
    case MapError::kBadMagic: return StatusCode::kInvalidArgument;
    case MapError::kVersion:
    case MapError::kConfigMismatch:
    case MapError::kNotInitialised: return StatusCode::kFailedPrecondition;
    case MapError::kIo: return StatusCode::kInternal;
    default: return StatusCode::kDataLoss;
  }
}

// A failed check: records the kind, returns a Status naming it.
Status Fail(MapError* error, MapError kind, const char* format, ...)
    __attribute__((format(printf, 3, 4)));
Status Fail(MapError* error, MapError kind, const char* format, ...) {
  char what[Status::kMessageCapacity];
  va_list args;
  va_start(args, format);
  std::vsnprintf(what, sizeof what, format, args);
  va_end(args);
  *error = kind;
  return Status::Error(CodeOf(kind), "map %s: %s", MapErrorName(kind), what);
}

// Descriptors are unit vectors, so every component is within [-1, 1] (up
// to rounding: kUnitBound); the integer kernels rely on a bound (Quantise
// and WidenQuery convert v * scale to int). Link cosines come from the
// compact kernels too, whose quantisation can take them a little past 1:
// they only need to be finite (kAnyFinite). NaN fails either test.
constexpr float kUnitBound = 1.001f;
constexpr float kAnyFinite = 3.4e38f;
bool AllWithin(const float* v, std::size_t n, float bound) {
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) ok &= v[i] >= -bound && v[i] <= bound;
  return ok;
}

// One load: the section table from the scan, then the parse (twice: check,
// then commit).
struct Loader {
  // The buffer's first half buffers reads, the second holds values read
  // only to be checked.
  Loader(const ByteSource& s, std::uint8_t* buffer, std::size_t bytes, const Config& c,
         LocationMap* m, VirtualLocation* v, FrameWindow* w, MapError* e)
      : source(s), read_buffer(buffer), read_capacity(bytes / 2), scratch(buffer + bytes / 2),
        scratch_capacity(bytes / 2), config(c), map(m), virtual_location(v), window(w),
        error(e) {}

  const ByteSource& source;
  std::uint8_t* read_buffer;
  std::size_t read_capacity;
  std::uint8_t* scratch;
  std::size_t scratch_capacity;
  // The PirfNav's config and stores; written only when commit.
  const Config& config;
  LocationMap* map;
  VirtualLocation* virtual_location;
  FrameWindow* window;
  MapError* error;
  bool commit = false;
  // STAT, applied by the caller after a commit.
  int frames_processed = 0;
  int last_window = 0;

  struct Found {
    std::uint64_t payload_at = 0;
    std::uint64_t bytes = 0;
    bool present = false;
    std::uint16_t version = 0;
  } found[kSectionCount];
  std::uint64_t file_bytes = 0;
  std::uint32_t file_version = 0;

  // Facts of earlier sections, for the checks of later ones.
  int last_frame = -1;
  int n_locations = 0;
  std::uint32_t total_pirfs = 0;
  int virtual_size = 0;
  // The optional FGST, applied by the caller after a commit.
  bool have_counters = false;
  std::uint64_t counters[3] = {};
  // The optional TRCK, applied by the caller after a commit.
  bool have_track_head = false;
  LoopDetector::TrackHead track_head;

  Status Scan();
  Status Parse();
  Status ParseSection(int s, RangeReader* r);
  Status ParseConf(RangeReader* r);
  Status ParseStat(RangeReader* r);
  Status ParseLocs(RangeReader* r);
  Status ParseLsta(RangeReader* r);
  Status ParsePirf(RangeReader* r);
  Status ParsePscr(RangeReader* r);
  Status ParsePpos(RangeReader* r);
  Status ParseVset(RangeReader* r);
  // n positions (PPOS, VSET) into dst when committing (else dst is nullptr).
  void Points(RangeReader* r, StoredPoint* dst, std::uint32_t n);
  Status ParseVloc(RangeReader* r);
  Status ParseVsid(RangeReader* r);
  Status ParseWind(RangeReader* r);
  Status ParseFgst(RangeReader* r);
  Status ParseTrck(RangeReader* r);
  Status ParseIndx(RangeReader* r);
  // n floats into dst when committing, else through the scratch buffer;
  // *in_range stays true while all are within [-bound, bound].
  bool Floats(RangeReader* r, float* dst, std::size_t n, bool* in_range,
              float bound = kUnitBound);
  // n bytes into dst when committing, else skipped through the scratch.
  bool Bytes(RangeReader* r, void* dst, std::size_t n);
  Status Short(int s, const RangeReader& r);
  Status Bad(int s, const char* format, ...) __attribute__((format(printf, 3, 4)));
};

Status Loader::Bad(int s, const char* format, ...) {
  char what[160];
  va_list args;
  va_start(args, format);
  std::vsnprintf(what, sizeof what, format, args);
  va_end(args);
  return Fail(error, MapError::kMalformed, "section %s: %s", kSections[s].name, what);
}

Status Loader::Short(int s, const RangeReader& r) {
  if (!r.io_status().ok()) {
    return Fail(error, MapError::kIo, "section %s: %s", kSections[s].name,
                r.io_status().message());
  }
  return Bad(s, "payload ends early");
}

Status Loader::Scan() {
  const std::uint64_t size = source.size();
  std::uint8_t h[kHeaderBytes];
  if (size >= sizeof kMagic) {
    PIRFNAV_TRY(source.ReadAt(0, h, sizeof kMagic));
    if (std::memcmp(h, kMagic, sizeof kMagic) != 0) {
      return Fail(error, MapError::kBadMagic, "not a PIRF-Nav map file (magic)");
    }
  }
  if (size < kHeaderBytes) {
    return Fail(error, MapError::kTruncated, "file has %llu bytes, its header alone %zu",
                static_cast<unsigned long long>(size), kHeaderBytes);
  }
  PIRFNAV_TRY(source.ReadAt(0, h, kHeaderBytes));
  if (Crc32(0, h, kHeaderBytes - 4) != LoadLe32(h + 36)) {
    return Fail(error, MapError::kChecksum, "file header CRC mismatch");
  }
  const std::uint32_t marker = LoadLe32(h + 12);
  if (marker != kEndianMarker) {
    return Fail(error, MapError::kEndianness,
                "endianness marker reads 0x%08x, expected 0x%08x (little-endian)", marker,
                kEndianMarker);
  }
  const std::uint32_t version = LoadLe32(h + 8);
  if (version == 1) {
    // Not migrated: a version-1 map has no keypoint positions, so no loop
    // closure to any of its locations could ever pass geometric
    // verification (FORMAT.md, Version history).
    return Fail(error, MapError::kVersion,
                "format version 1 (written before keypoint positions were stored, which "
                "geometric verification needs); this build reads version %u: rebuild the "
                "map from its frames",
                MapFile::kFormatVersion);
  }
  if (version != MapFile::kFormatVersion && version != 2) {
    return Fail(error, MapError::kVersion, "format version %u; this build reads versions 2-%u",
                version, MapFile::kFormatVersion);
  }
  file_version = version;
  const std::uint32_t n_sections = LoadLe32(h + 16);
  file_bytes = LoadLe64(h + 24);
  if (size < file_bytes) {
    return Fail(error, MapError::kTruncated, "file has %llu of its %llu bytes",
                static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(file_bytes));
  }
  if (size > file_bytes) {
    return Fail(error, MapError::kMalformed, "%llu bytes after the end the header gives",
                static_cast<unsigned long long>(size - file_bytes));
  }
  if (n_sections > kMaxSections) {
    return Fail(error, MapError::kMalformed, "%u sections", n_sections);
  }

  std::uint64_t pos = kHeaderBytes;
  int last_known = -1;
  for (std::uint32_t i = 0; i < n_sections; ++i) {
    std::uint8_t sh[kSectionHeaderBytes];
    if (file_bytes - pos < kSectionHeaderBytes) {
      return Fail(error, MapError::kMalformed, "section %u header past the end", i);
    }
    PIRFNAV_TRY(source.ReadAt(pos, sh, sizeof sh));
    if (Crc32(0, sh, 20) != LoadLe32(sh + 20)) {
      return Fail(error, MapError::kChecksum, "header CRC mismatch of section %u (at %llu)", i,
                  static_cast<unsigned long long>(pos));
    }
    const std::uint32_t tag = LoadLe32(sh);
    const std::uint16_t sversion = LoadLe16(sh + 4);
    const std::uint16_t flags = LoadLe16(sh + 6);
    const std::uint64_t bytes = LoadLe64(sh + 8);
    const std::uint32_t crc = LoadLe32(sh + 16);
    char name[5] = {static_cast<char>(sh[0]), static_cast<char>(sh[1]),
                    static_cast<char>(sh[2]), static_cast<char>(sh[3]), 0};
    for (char& c : name) {
      if (c != 0 && (c < 32 || c > 126)) c = '?';
    }
    pos += kSectionHeaderBytes;
    if (bytes > file_bytes - pos) {
      return Fail(error, MapError::kMalformed, "section %s longer than the file", name);
    }
    int known = -1;
    for (int s = 0; s < kSectionCount; ++s) {
      if (kSections[s].tag == tag) known = s;
    }
    if (known < 0 && (flags & kSectionOptional) == 0) {
      return Fail(error, MapError::kVersion,
                  "required section %s unknown to this build (a newer writer?)", name);
    }
    if (known >= 0) {
      if (sversion == 0 || sversion > kSections[known].version) {
        return Fail(error, MapError::kVersion, "section %s version %u; this build reads <= %u",
                    name, sversion, kSections[known].version);
      }
      if (known <= last_known) {
        return Fail(error, MapError::kMalformed, "section %s repeated or out of order", name);
      }
      last_known = known;
      found[known] = Found{pos, bytes, true, sversion};
    }
    // The payload's CRC, in buffer-sized pieces.
    std::uint32_t c = 0;
    for (std::uint64_t done = 0; done < bytes;) {
      const std::size_t k = static_cast<std::size_t>(
          bytes - done < read_capacity ? bytes - done : read_capacity);
      Status rs = source.ReadAt(pos + done, read_buffer, k);
      if (!rs.ok()) return Fail(error, MapError::kIo, "section %s: %s", name, rs.message());
      c = Crc32(c, read_buffer, k);
      done += k;
    }
    if (c != crc) {
      return Fail(error, MapError::kChecksum, "payload CRC mismatch of section %s", name);
    }
    pos += bytes;
  }
  if (pos != file_bytes) {
    return Fail(error, MapError::kMalformed, "%llu bytes after the last section",
                static_cast<unsigned long long>(file_bytes - pos));
  }
  for (int s = 0; s < kSectionCount; ++s) {
    // Version 2 predates the verification sets: its maps have none.
    const bool absent_ok = s == kVset && file_version == 2;
    if (!found[s].present && (kSections[s].flags & kSectionOptional) == 0 && !absent_ok) {
      return Fail(error, MapError::kMalformed, "section %s missing", kSections[s].name);
    }
  }
  return Status::Ok();
}

Status Loader::Parse() {
  for (int s = 0; s < kSectionCount; ++s) {
    if (!found[s].present) continue;  // an optional one (Scan checked)
    RangeReader r(source, found[s].payload_at, found[s].payload_at + found[s].bytes,
                  read_buffer, read_capacity);
    PIRFNAV_TRY(ParseSection(s, &r));
    if (r.failed()) return Short(s, r);
    if (r.remaining() != 0) {
      return Bad(s, "%llu bytes after its content",
                 static_cast<unsigned long long>(r.remaining()));
    }
  }
  return Status::Ok();
}

Status Loader::ParseSection(int s, RangeReader* r) {
  switch (s) {
    case kConf: return ParseConf(r);
    case kStat: return ParseStat(r);
    case kLocs: return ParseLocs(r);
    case kLsta: return ParseLsta(r);
    case kPirf: return ParsePirf(r);
    case kPscr: return ParsePscr(r);
    case kPpos: return ParsePpos(r);
    case kVset: return ParseVset(r);
    case kVloc: return ParseVloc(r);
    case kVsid: return ParseVsid(r);
    case kWind: return ParseWind(r);
    case kFgst: return ParseFgst(r);
    case kTrck: return ParseTrck(r);
    case kIndx: return ParseIndx(r);
    default: return Bad(s, "no parser");
  }
}

bool Loader::Bytes(RangeReader* r, void* dst, std::size_t n) {
  if (commit) return r->Read(dst, n);
  while (n > 0) {
    const std::size_t k = n < scratch_capacity ? n : scratch_capacity;
    if (!r->Read(scratch, k)) return false;
    n -= k;
  }
  return true;
}

bool Loader::Floats(RangeReader* r, float* dst, std::size_t n, bool* in_range,
                    float bound) {
  if (commit) {
    if (!r->F32s(dst, n)) return false;
    *in_range = AllWithin(dst, n, bound) && *in_range;
    return true;
  }
  auto* tmp = reinterpret_cast<float*>(scratch);
  const std::size_t chunk = scratch_capacity / sizeof(float);
  while (n > 0) {
    const std::size_t k = n < chunk ? n : chunk;
    if (!r->F32s(tmp, k)) return false;
    *in_range = AllWithin(tmp, k, bound) && *in_range;
    n -= k;
  }
  return true;
}

Status Loader::ParseConf(RangeReader* r) {
    FieldView fields[kFieldCount];
  CollectFields(config, fields);
  bool seen[kFieldCount] = {};
  std::uint32_t n = 0;
  if (!r->U32(&n)) return Status::Ok();  // Parse() reports the short payload
  if (n > 4096) return Bad(kConf, "%u fields", n);
  char have[32], want[32];
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint8_t len = 0, type = 0;
    std::uint64_t value = 0;
    char name[256];
    if (!r->U8(&len) || !r->Read(name, len) || !r->U8(&type) || !r->U64(&value)) {
      return Status::Ok();
    }
    name[len] = '\0';
    if (std::strlen(name) != len) return Bad(kConf, "field %u: name holds a NUL", i);
    int f = 0;
    while (f < kFieldCount && std::strcmp(fields[f].name, name) != 0) ++f;
    if (f == kFieldCount) {
      return Fail(error, MapError::kConfigMismatch,
                  "parameter '%s' of the map is unknown to this build", name);
    }
    if (seen[f]) return Bad(kConf, "parameter %s twice", name);
    seen[f] = true;
    if (type != fields[f].type) {
      return Fail(error, MapError::kConfigMismatch, "config.%s has type %u in the map", name,
                  type);
    }
    if (value != fields[f].value) {
      FormatValue(type, value, have, sizeof have);
      FormatValue(type, fields[f].value, want, sizeof want);
      return Fail(error, MapError::kConfigMismatch, "config.%s is %s in the map, %s here",
                  name, have, want);
    }
  }
  // A parameter added after the map was saved: what the map holds does not
  // depend on it, and it is accepted at the parameter's default only. The
  // frames after the load follow this build's rules; where a rule came with
  // the parameter (n_pirf_shrink's window, the geom_* limits) they differ
  // from those of the build that saved the map.
  for (int f = 0; f < kFieldCount; ++f) {
    if (seen[f] || fields[f].value == fields[f].default_value) continue;
    FormatValue(fields[f].type, fields[f].default_value, have, sizeof have);
    FormatValue(fields[f].type, fields[f].value, want, sizeof want);
    return Fail(error, MapError::kConfigMismatch,
                "config.%s is not in the map (it predates the parameter; it loads at the "
                "default %s only), %s here",
                fields[f].name, have, want);
  }
  return Status::Ok();
}

Status Loader::ParseStat(RangeReader* r) {
  std::int32_t last = 0, processed = 0, w = 0;
  if (!r->I32(&last) || !r->I32(&processed) || !r->I32(&w)) return Status::Ok();
  const Config& c = config;
  if (last < -1) return Bad(kStat, "last frame %d", last);
  // Frame indices strictly increase from 0.
  if (processed < 0 || static_cast<std::int64_t>(processed) > static_cast<std::int64_t>(last) + 1) {
    return Bad(kStat, "%d frames processed up to frame %d", processed, last);
  }
  if (w < 2 || w > c.window_max) return Bad(kStat, "window %d", w);
  last_frame = last;
  frames_processed = processed;
  last_window = w;
  return Status::Ok();
}

Status Loader::ParseLocs(RangeReader* r) {
  const Config& c = config;
  std::uint32_t n = 0;
  if (!r->U32(&n)) return Status::Ok();
  if (n > static_cast<std::uint32_t>(c.max_locations)) {
    return Bad(kLocs, "%u locations, capacity %d", n, c.max_locations);
  }
  LocationMap* target = commit ? map : nullptr;
  if (target) target->Clear();
  std::int64_t previous = -1;
  std::uint64_t total = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    std::int32_t frame = 0;
    std::uint16_t n_pirf = 0;
    if (!r->I32(&frame) || !r->U16(&n_pirf)) return Status::Ok();
    if (frame <= previous || frame > last_frame) {
      return Bad(kLocs, "location %u: frame %d after %lld (last frame %d)", i, frame,
                 static_cast<long long>(previous), last_frame);
    }
    if (n_pirf < 1 || n_pirf > c.max_pirfs_per_image) {
      return Bad(kLocs, "location %u: %u PIRFs", i, n_pirf);
    }
    total += n_pirf;
    if (total > static_cast<std::uint64_t>(c.max_stored_pirfs)) {
      return Bad(kLocs, "more PIRFs than the store holds (%d)", c.max_stored_pirfs);
    }
    previous = frame;
    if (target) target->RestoreLocation(frame, n_pirf);
  }
  n_locations = static_cast<int>(n);
  total_pirfs = static_cast<std::uint32_t>(total);
  return Status::Ok();
}

Status Loader::ParsePirf(RangeReader* r) {
  std::uint8_t kind = 0, pad[3] = {};
  std::uint32_t count = 0;
  if (!r->U8(&kind) || !r->Read(pad, 3) || !r->U32(&count)) return Status::Ok();
  const bool compact = map->compact();
  if (kind != (compact ? 1 : 0) || pad[0] || pad[1] || pad[2]) {
    return Bad(kPirf, "store kind %u, this map's is %d", kind, compact ? 1 : 0);
  }
  if (count != total_pirfs) {
    return Bad(kPirf, "%u PIRFs, the locations own %u", count, total_pirfs);
  }
  if (compact) {
    if (!Bytes(r, commit ? map->mutable_compact_pirfs() : nullptr,
               static_cast<std::size_t>(count) * sizeof(CompactDescriptor))) {
      return Status::Ok();
    }
  } else {
    bool in_range = true;
    if (!Floats(r, commit ? map->mutable_pirfs()->v : nullptr,
                static_cast<std::size_t>(count) * kDescriptorLength, &in_range)) {
      return Status::Ok();
    }
    if (!in_range) return Bad(kPirf, "a PIRF component is outside [-1, 1]");
  }
  // A saved tree (INDX) is filled in by ParseIndx; else rebuild.
  if (commit && !found[kIndx].present) map->RebuildIndex();
  return Status::Ok();
}

Status Loader::ParseVloc(RangeReader* r) {
  const Config& c = config;
  std::uint32_t size = 0;
  std::uint64_t rng = 0, replacements = 0, rebuilds = 0;
  if (!r->U32(&size) || !r->U64(&rng) || !r->U64(&replacements) || !r->U64(&rebuilds)) {
    return Status::Ok();
  }
  if (size > static_cast<std::uint32_t>(c.virtual_capacity)) {
    return Bad(kVloc, "%u samples, capacity %d", size, c.virtual_capacity);
  }
  // ~0 is the detector's "never synchronised" mark (LoopDetector).
  if (rebuilds == ~std::uint64_t{0}) return Bad(kVloc, "rebuild count");
  VirtualLocation& v = *virtual_location;
  int* frames = commit ? v.mutable_source_frames() : reinterpret_cast<int*>(scratch);
  for (std::uint32_t i = 0; i < size; ++i) {
    std::int32_t f = 0;
    if (!r->I32(&f)) return Status::Ok();
    if (f < 0 || f > last_frame) return Bad(kVloc, "sample %u: frame %d", i, f);
    if (commit) frames[i] = f;
  }
  bool in_range = true;
  if (!Floats(r, commit ? v.mutable_pirfs()->v : nullptr,
              static_cast<std::size_t>(size) * kDescriptorLength, &in_range)) {
    return Status::Ok();
  }
  if (!in_range) return Bad(kVloc, "a sample component is outside [-1, 1]");
  if (commit) v.Restore(static_cast<int>(size), replacements, rebuilds, rng);
  virtual_size = static_cast<int>(size);
  return Status::Ok();
}

Status Loader::ParseLsta(RangeReader* r) {
  std::uint32_t n = 0, next = 0;
  if (!r->U32(&n) || !r->U32(&next)) return Status::Ok();
  if (n != static_cast<std::uint32_t>(n_locations)) {
    return Bad(kLsta, "%u records for %d locations", n, n_locations);
  }
  // Ordinals strictly increase (steps 2-4 rely on it) and stay below the
  // next one to give.
  std::int64_t previous = -1;
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint16_t hits = 0;
    std::int32_t last_seen = 0;
    std::uint32_t ordinal = 0;
    if (!r->U16(&hits) || !r->I32(&last_seen) || !r->U32(&ordinal)) return Status::Ok();
    if (last_seen < 0 || last_seen > last_frame) {
      return Bad(kLsta, "location %u last seen at frame %d", i, last_seen);
    }
    if (ordinal <= previous || ordinal >= next) {
      return Bad(kLsta, "location %u: ordinal %u (previous %lld, next %u)", i, ordinal,
                 static_cast<long long>(previous), next);
    }
    previous = ordinal;
    if (commit) map->RestoreSeen(static_cast<int>(i), hits, last_seen, ordinal);
  }
  if (commit) map->RestoreNextOrdinal(next);
  return Status::Ok();
}

Status Loader::ParsePscr(RangeReader* r) {
  std::uint32_t n = 0;
  if (!r->U32(&n)) return Status::Ok();
  if (n != total_pirfs) return Bad(kPscr, "%u scores for %u PIRFs", n, total_pirfs);
  // Scores are int16, any value; little-endian pairs of bytes.
  std::uint8_t* bytes = scratch;
  std::int16_t* dst = commit ? map->mutable_scores() : nullptr;
  const std::size_t chunk = scratch_capacity / 2;
  for (std::uint32_t done = 0; done < n;) {
    const std::uint32_t k = static_cast<std::uint32_t>(n - done < chunk ? n - done : chunk);
    if (!r->Read(bytes, static_cast<std::size_t>(k) * 2)) return Status::Ok();
    for (std::uint32_t i = 0; dst != nullptr && i < k; ++i) {
      dst[done + i] = static_cast<std::int16_t>(LoadLe16(bytes + 2 * i));
    }
    done += k;
  }
  return Status::Ok();
}

Status Loader::ParseVset(RangeReader* r) {
  std::uint32_t n = 0, total = 0;
  if (!r->U32(&n) || !r->U32(&total)) return Status::Ok();
  if (n != static_cast<std::uint32_t>(n_locations)) {
    return Bad(kVset, "%u sets for %d locations", n, n_locations);
  }
  const std::uint32_t capacity = map->sets().capacity();
  if (total > capacity) {
    return Bad(kVset, "%u keypoints, this config's sets hold %u (geom_keypoint_store)", total,
               capacity);
  }
  VerificationSets* sets = commit ? &map->mutable_sets() : nullptr;
  if (sets) sets->Clear();
  // Version 1: u16 count per set. Version 2: u16 count, u16 of them the
  // second view, i32 its frame.
  const bool views = found[kVset].version >= 2;
  const std::size_t record = views ? 8 : 2;
  std::uint64_t sum = 0;
  std::uint8_t* bytes = scratch;
  const std::size_t chunk = scratch_capacity / record;
  for (std::uint32_t done = 0; done < n;) {
    const std::uint32_t k = static_cast<std::uint32_t>(n - done < chunk ? n - done : chunk);
    if (!r->Read(bytes, static_cast<std::size_t>(k) * record)) return Status::Ok();
    for (std::uint32_t i = 0; i < k; ++i) {
      const std::uint8_t* at = bytes + record * i;
      const std::uint16_t count = LoadLe16(at);
      const std::uint16_t second = views ? LoadLe16(at + 2) : 0;
      const auto second_frame = views ? static_cast<std::int32_t>(LoadLe32(at + 4)) : -1;
      if (second > 0 && (second >= count || second > kMaxGeomKeypoints || second_frame < 0 ||
                         second_frame > last_frame)) {
        return Bad(kVset, "set %u: second view of %u keypoints (of %u) from frame %d", done + i,
                   second, count, second_frame);
      }
      if (count - second > kMaxGeomKeypoints) {
        return Bad(kVset, "set %u of %u keypoints (at most %d)", done + i, count - second,
                   kMaxGeomKeypoints);
      }
      sum += count;
      if (sum > total) return Bad(kVset, "set sizes add up to more than %u", total);
      if (sets) sets->RestoreSet(count, second, second_frame);
    }
    done += k;
  }
  if (sum != total) {
    return Bad(kVset, "set sizes add up to %llu, not %u", static_cast<unsigned long long>(sum),
               total);
  }
  // Codes are any bytes; positions any u16 pair (as PPOS).
  if (total > 0 &&
      !Bytes(r, commit ? static_cast<void*>(sets->mutable_descriptors()) : nullptr,
             static_cast<std::size_t>(total) * sizeof(CompactDescriptor))) {
    return Status::Ok();
  }
  Points(r, commit ? sets->mutable_points() : nullptr, total);
  if (!views) return Status::Ok();
  // The held view: u16 n, i32 frame, n codes, n positions.
  std::uint16_t held = 0;
  std::int32_t held_frame = -1;
  if (!r->U16(&held) || !r->I32(&held_frame)) return Status::Ok();
  if (held > map->sets().hold_capacity() ||
      (held > 0 && (held_frame < 0 || held_frame > last_frame))) {
    return Bad(kVset, "held view of %u keypoints (this config holds %d) from frame %d", held,
               map->sets().hold_capacity(), held_frame);
  }
  if (held > 0 &&
      !Bytes(r, commit ? static_cast<void*>(sets->mutable_held_descriptors()) : nullptr,
             static_cast<std::size_t>(held) * sizeof(CompactDescriptor))) {
    return Status::Ok();
  }
  Points(r, commit ? sets->mutable_held_points() : nullptr, held);
  if (sets) sets->RestoreHeld(held, held_frame);
  return Status::Ok();
}

Status Loader::ParsePpos(RangeReader* r) {
  std::uint32_t n = 0;
  if (!r->U32(&n)) return Status::Ok();
  if (n != total_pirfs) return Bad(kPpos, "%u positions for %u PIRFs", n, total_pirfs);
  Points(r, commit ? map->mutable_points() : nullptr, n);
  return Status::Ok();
}

void Loader::Points(RangeReader* r, StoredPoint* dst, std::uint32_t n) {
  // Any u16 pair is a position (1/8 px fixed point; 0xffff unknown, see
  // core/image_point.h); little-endian x then y. A short read leaves r
  // failed, which Parse() reports.
  std::uint8_t* bytes = scratch;
  const std::size_t chunk = scratch_capacity / 4;
  for (std::uint32_t done = 0; done < n;) {
    const std::uint32_t k = static_cast<std::uint32_t>(n - done < chunk ? n - done : chunk);
    if (!r->Read(bytes, static_cast<std::size_t>(k) * 4)) return;
    for (std::uint32_t i = 0; dst != nullptr && i < k; ++i) {
      dst[done + i].x = LoadLe16(bytes + 4 * i);
      dst[done + i].y = LoadLe16(bytes + 4 * i + 2);
    }
    done += k;
  }
}

Status Loader::ParseVsid(RangeReader* r) {
  std::uint32_t n = 0;
  if (!r->U32(&n)) return Status::Ok();
  if (n != static_cast<std::uint32_t>(virtual_size)) {
    return Bad(kVsid, "%u store ids for %d samples", n, virtual_size);
  }
  std::uint32_t* dst = commit ? virtual_location->mutable_store_ids() : nullptr;
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint32_t id = 0;
    if (!r->U32(&id)) return Status::Ok();
    if (id != VirtualLocation::kNoStoreId && id >= total_pirfs) {
      return Bad(kVsid, "sample %u copies PIRF %u of %u", i, id, total_pirfs);
    }
    if (dst) dst[i] = id;
  }
  return Status::Ok();
}

Status Loader::ParseFgst(RangeReader* r) {
  for (std::uint64_t& c : counters) {
    if (!r->U64(&c)) return Status::Ok();
  }
  have_counters = true;
  return Status::Ok();
}

Status Loader::ParseTrck(RangeReader* r) {
  std::uint64_t ordinal = 0;
  std::int32_t frame = 0, span = 0;
  if (!r->U64(&ordinal) || !r->I32(&frame) || !r->I32(&span)) return Short(kTrck, *r);
  // Any head is accepted that the detector could have made: an ordinal of
  // a location made so far (or none), a frame not after the last, a span
  // of at least one frame.
  const auto head = static_cast<std::int64_t>(ordinal);
  if (head < -1 || frame > last_frame || span < 1) {
    return Bad(kTrck, "head ordinal %lld, frame %d, span %d (last frame %d)",
               static_cast<long long>(head), frame, span, last_frame);
  }
  track_head = {head, frame, span};
  have_track_head = true;
  return Status::Ok();
}

Status Loader::ParseIndx(RangeReader* r) {
  PirfIndex* index = map->mutable_index();
  if (index == nullptr) return Bad(kIndx, "an index, but this map has none (pirf_index off)");
  // Checking: one pass per window of ids (persist/index_section.h); the
  // later ones through a reader of their own, once the first has read the
  // payload whole (so the shared read buffer holds nothing unread).
  const int passes = commit ? 1 : persist::IndexSection::Passes(*index);
  for (int pass = 0; pass < (passes > 0 ? passes : 1); ++pass) {
    RangeReader again(source, found[kIndx].payload_at,
                      found[kIndx].payload_at + found[kIndx].bytes, read_buffer, read_capacity);
    RangeReader* reader = pass == 0 ? r : &again;
    const Status s = persist::IndexSection::Parse(reader, total_pirfs, commit, pass, index);
    if (s.code() == StatusCode::kFailedPrecondition) {
      return Fail(error, MapError::kConfigMismatch, "section INDX: %s", s.message());
    }
    if (!s.ok()) return Bad(kIndx, "%s", s.message());
    if (reader->failed()) return pass == 0 ? Status::Ok() : Short(kIndx, *reader);
    if (reader->remaining() != 0) return Status::Ok();  // Parse() reports it
  }
  return Status::Ok();
}

Status Loader::ParseWind(RangeReader* r) {
  const Config& c = config;
  std::uint32_t max_frames = 0, size = 0;
  if (!r->U32(&max_frames) || !r->U32(&size)) return Status::Ok();
  if (max_frames != static_cast<std::uint32_t>(c.window_max) || size > max_frames) {
    return Bad(kWind, "%u of %u frames (window_max %d)", size, max_frames, c.window_max);
  }
  if (commit) window->Clear();
  std::int64_t previous_frame = -1;
  std::uint32_t previous_count = 0;
  for (std::uint32_t k = 0; k < size; ++k) {  // oldest first
    std::int32_t frame = 0;
    std::uint32_t count = 0;
    if (!r->I32(&frame) || !r->U32(&count)) return Status::Ok();
    if (frame <= previous_frame || frame > last_frame) {
      return Bad(kWind, "frame %d after %lld", frame, static_cast<long long>(previous_frame));
    }
    if (count > static_cast<std::uint32_t>(c.max_keypoints)) {
      return Bad(kWind, "frame %d: %u features", frame, count);
    }
    WindowFrame* f = nullptr;
    if (commit) {
      f = &window->Push(frame);
      f->count = static_cast<int>(count);
    }
    bool in_range = true;
    if (!Floats(r, f ? f->descriptors->v : nullptr,
                static_cast<std::size_t>(count) * kDescriptorLength, &in_range)) {
      return Status::Ok();
    }
    // Links to the frame before: -1 or an index into it. The oldest
    // frame's links point out of the window and are never followed; when
    // the window is not full it is the first frame after a reset (none).
    const bool oldest = k == 0;
    const std::int64_t link_end = oldest ? (size < max_frames ? 0 : c.max_keypoints)
                                         : static_cast<std::int64_t>(previous_count);
    auto* links = reinterpret_cast<std::int32_t*>(scratch);
    const std::size_t chunk = scratch_capacity / sizeof(std::int32_t);
    for (std::uint32_t done = 0; done < count;) {
      const std::uint32_t n = static_cast<std::uint32_t>(
          count - done < chunk ? count - done : chunk);
      std::int32_t* dst = f ? f->match_prev + done : links;
      if (!r->I32s(dst, n)) return Status::Ok();
      for (std::uint32_t i = 0; i < n; ++i) {
        if (dst[i] < -1 || dst[i] >= link_end) {
          return Bad(kWind, "frame %d: feature %u links to %d", frame, done + i, dst[i]);
        }
      }
      done += n;
    }
    if (!Floats(r, f ? f->match_cos : nullptr, count, &in_range, kAnyFinite)) {
      return Status::Ok();
    }
    if (!in_range) {
      return Bad(kWind, "frame %d: a descriptor component outside [-1, 1] or a cosine not finite",
                 frame);
    }
    if (oldest) {
      // Chain lengths of the oldest frame (saved); later frames' follow
      // from their links exactly as the sequential matcher sets them.
      for (std::uint32_t done = 0; done < count;) {
        const std::uint32_t n = static_cast<std::uint32_t>(
            count - done < scratch_capacity ? count - done : scratch_capacity);
        std::uint8_t* dst = f ? f->chain_len + done : scratch;
        if (!r->Read(dst, n)) return Status::Ok();
        for (std::uint32_t i = 0; i < n; ++i) {
          const int limit = size < max_frames ? 1 : c.window_max;
          if (dst[i] < 1 || dst[i] > limit) {
            return Bad(kWind, "oldest frame: chain length %u", dst[i]);
          }
        }
        done += n;
      }
    } else if (f) {
      const WindowFrame& before = window->Back(1);
      for (std::uint32_t i = 0; i < count; ++i) {
        const int p = f->match_prev[i];
        const int len = p < 0 ? 1 : before.chain_len[p] + 1;
        f->chain_len[i] = static_cast<std::uint8_t>(len < c.window_max ? len : c.window_max);
      }
    }
    previous_frame = frame;
    previous_count = count;
  }
  return Status::Ok();
}

// ---- saving ----

void WriteHeader(std::uint32_t sections, std::uint64_t file_bytes, std::uint8_t* h) {
  std::memset(h, 0, kHeaderBytes);
  std::memcpy(h, kMagic, sizeof kMagic);
  StoreLe32(h + 8, MapFile::kFormatVersion);
  StoreLe32(h + 12, kEndianMarker);
  StoreLe32(h + 16, sections);
  StoreLe32(h + 20, 0);  // flags
  StoreLe64(h + 24, file_bytes);
  StoreLe32(h + 32, 0);  // reserved
  StoreLe32(h + 36, Crc32(0, h, kHeaderBytes - 4));
}

// n positions as PPOS and VSET store them: u16 x, u16 y each.
void PutPoints(FileWriter* w, const StoredPoint* points, std::uint32_t n) {
  for (std::uint32_t i = 0; i < n; ++i) {
    w->U16(points[i].x);
    w->U16(points[i].y);
  }
}

}  // namespace

const char* MapErrorName(MapError error) {
  switch (error) {
    case MapError::kNone: return "ok";
    case MapError::kIo: return "i/o error";
    case MapError::kBadMagic: return "bad magic";
    case MapError::kVersion: return "unsupported version";
    case MapError::kEndianness: return "bad endianness marker";
    case MapError::kTruncated: return "truncated";
    case MapError::kChecksum: return "checksum mismatch";
    case MapError::kMalformed: return "malformed";
    case MapError::kConfigMismatch: return "config mismatch";
    case MapError::kNotInitialised: return "not initialised";
    case MapError::kChangedWhileLoading: return "changed while loading";
  }
  return "?";
}

Status MapFile::SaveToFd(const PirfNav& nav, int fd) {
  FileWriter w(fd, buffer_, kBufferBytes);
  std::uint8_t header[kHeaderBytes] = {};
  w.Put(header, sizeof header);  // completed at the end

  w.BeginSection(kSections[kConf].tag, kSections[kConf].version, 0);
  FieldView fields[kFieldCount];
  CollectFields(nav.config_, fields);
  w.U32(kFieldCount);
  for (const FieldView& f : fields) {
    const std::size_t len = std::strlen(f.name);
    w.U8(static_cast<std::uint8_t>(len));
    w.Put(f.name, len);
    w.U8(f.type);
    w.U64(f.value);
  }
  w.EndSection();

  w.BeginSection(kSections[kStat].tag, kSections[kStat].version, 0);
  w.I32(nav.last_frame_);
  w.I32(nav.frames_processed_);
  w.I32(nav.last_window_);
  w.EndSection();

  const LocationMap& map = nav.map_;
  w.BeginSection(kSections[kLocs].tag, kSections[kLocs].version, 0);
  w.U32(static_cast<std::uint32_t>(map.size()));
  for (int i = 0; i < map.size(); ++i) {
    w.I32(map.location(i).source_frame);
    w.U16(map.location(i).n_pirf);
  }
  w.EndSection();

  w.BeginSection(kSections[kLsta].tag, kSections[kLsta].version, 0);
  w.U32(static_cast<std::uint32_t>(map.size()));
  w.U32(map.locations_added());
  for (int i = 0; i < map.size(); ++i) {
    w.U16(map.location(i).hits);
    w.I32(map.location(i).last_seen);
    w.U32(map.ordinals()[i]);
  }
  w.EndSection();

  w.BeginSection(kSections[kPirf].tag, kSections[kPirf].version, 0);
  const std::uint32_t count = map.stored_pirfs();
  w.U8(map.compact() ? 1 : 0);
  const std::uint8_t pad[3] = {};
  w.Put(pad, 3);
  w.U32(count);
  if (map.compact()) {
    w.Put(map.compact_pirfs(), static_cast<std::size_t>(count) * sizeof(CompactDescriptor));
  } else if (count > 0) {
    w.F32s(map.pirfs()->v, static_cast<std::size_t>(count) * kDescriptorLength);
  }
  w.EndSection();

  w.BeginSection(kSections[kPscr].tag, kSections[kPscr].version, 0);
  w.U32(count);
  for (std::uint32_t i = 0; i < count; ++i) w.U16(static_cast<std::uint16_t>(map.scores()[i]));
  w.EndSection();

  w.BeginSection(kSections[kPpos].tag, kSections[kPpos].version, 0);
  w.U32(count);
  PutPoints(&w, map.points(), count);
  w.EndSection();

  const VerificationSets& sets = map.sets();
  w.BeginSection(kSections[kVset].tag, kSections[kVset].version, 0);
  w.U32(static_cast<std::uint32_t>(map.size()));
  w.U32(sets.stored());
  for (int i = 0; i < map.size(); ++i) {
    w.U16(static_cast<std::uint16_t>(sets.count(i)));
    w.U16(static_cast<std::uint16_t>(sets.second_count(i)));
    w.I32(sets.second_frame(i));
  }
  if (sets.stored() > 0) {
    w.Put(sets.descriptors(), static_cast<std::size_t>(sets.stored()) * sizeof(CompactDescriptor));
  }
  PutPoints(&w, sets.points(), sets.stored());
  const auto held = static_cast<std::uint16_t>(sets.held_count());
  w.U16(held);
  w.I32(sets.held_frame());
  if (held > 0) {
    w.Put(sets.held_descriptors(), static_cast<std::size_t>(held) * sizeof(CompactDescriptor));
  }
  PutPoints(&w, sets.held_points(), held);
  w.EndSection();

  const VirtualLocation& v = nav.virtual_;
  w.BeginSection(kSections[kVloc].tag, kSections[kVloc].version, 0);
  w.U32(static_cast<std::uint32_t>(v.size()));
  w.U64(v.rng().state());
  w.U64(v.replacements());
  w.U64(v.rebuilds());
  w.I32s(v.source_frames(), static_cast<std::size_t>(v.size()));
  if (v.size() > 0) w.F32s(v.pirfs()->v, static_cast<std::size_t>(v.size()) * kDescriptorLength);
  w.EndSection();

  w.BeginSection(kSections[kVsid].tag, kSections[kVsid].version, 0);
  w.U32(static_cast<std::uint32_t>(v.size()));
  for (int i = 0; i < v.size(); ++i) w.U32(v.store_ids()[i]);
  w.EndSection();

  const FrameWindow& window = nav.window_;
  w.BeginSection(kSections[kWind].tag, kSections[kWind].version, 0);
  w.U32(static_cast<std::uint32_t>(window.max_frames()));
  w.U32(static_cast<std::uint32_t>(window.size()));
  for (int k = window.size() - 1; k >= 0; --k) {
    const WindowFrame& f = window.Back(k);
    const auto n = static_cast<std::size_t>(f.count);
    w.I32(f.frame_index);
    w.U32(static_cast<std::uint32_t>(f.count));
    if (n > 0) w.F32s(f.descriptors->v, n * kDescriptorLength);
    w.I32s(f.match_prev, n);
    w.F32s(f.match_cos, n);
    if (k == window.size() - 1) w.Put(f.chain_len, n);
  }
  w.EndSection();

  w.BeginSection(kSections[kFgst].tag, kSections[kFgst].version, kSectionOptional);
  w.U64(nav.forgetting_.events());
  w.U64(nav.forgetting_.forgotten_locations());
  w.U64(nav.forgetting_.removed_pirfs());
  w.EndSection();

  const LoopDetector::TrackHead head = nav.detector_.track_head();
  w.BeginSection(kSections[kTrck].tag, kSections[kTrck].version, kSectionOptional);
  w.U64(static_cast<std::uint64_t>(head.ordinal));
  w.I32(head.frame);
  w.I32(head.span);
  w.EndSection();

  std::uint32_t sections = kSectionCount - 1;
  const PirfIndex* index = map.index();
  if (index != nullptr && persist::IndexSection::Fits(*index)) {
    w.BeginSection(kSections[kIndx].tag, kSections[kIndx].version, kSectionOptional);
    persist::IndexSection::Write(*index, &w);
    w.EndSection();
    ++sections;
  }

  const std::uint64_t total = w.offset();
  WriteHeader(sections, total, header);
  w.PatchAt(0, header, sizeof header);
  stats_.bytes = total;
  return w.Finish();
}

Status MapFile::Save(const PirfNav& nav, const char* path) {
  error_ = MapError::kNone;
  if (!nav.initialised_) {
    return Fail(&error_, MapError::kNotInitialised, "save before PirfNav::Init");
  }
  const int n = std::snprintf(tmp_path_, sizeof tmp_path_, "%s.tmp", path);
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof tmp_path_) {
    return Fail(&error_, MapError::kIo, "path too long: %s", path);
  }
  const int fd = ::open(tmp_path_, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return Fail(&error_, MapError::kIo, "cannot create %s: %s", tmp_path_,
                std::strerror(errno));
  }
  Status s = SaveToFd(nav, fd);
  if (s.ok() && ::fsync(fd) != 0) {
    s = Status::Error(StatusCode::kInternal, "fsync: %s", std::strerror(errno));
  }
  if (::close(fd) != 0 && s.ok()) {
    s = Status::Error(StatusCode::kInternal, "close: %s", std::strerror(errno));
  }
  if (s.ok() && std::rename(tmp_path_, path) != 0) {
    s = Status::Error(StatusCode::kInternal, "rename to %s: %s", path, std::strerror(errno));
  }
  if (!s.ok()) {
    ::unlink(tmp_path_);
    return Fail(&error_, MapError::kIo, "%s: %s", path, s.message());
  }
  // The rename is durable once the directory entry is: fsync the directory.
  const char* slash = std::strrchr(path, '/');
  if (slash == nullptr) {
    std::snprintf(tmp_path_, sizeof tmp_path_, ".");
  } else {
    const std::size_t len = slash == path ? 1 : static_cast<std::size_t>(slash - path);
    std::memcpy(tmp_path_, path, len);
    tmp_path_[len] = '\0';
  }
  const int dir = ::open(tmp_path_, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0 || ::fsync(dir) != 0) {
    const int e = errno;
    if (dir >= 0) ::close(dir);
    return Fail(&error_, MapError::kIo, "fsync of directory %s: %s", tmp_path_, std::strerror(e));
  }
  ::close(dir);
  stats_.locations = nav.map_.size();
  stats_.pirfs = nav.map_.stored_pirfs();
  stats_.last_frame = nav.last_frame_;
  return Status::Ok();
}

Status MapFile::LoadFrom(const ByteSource& source, PirfNav* nav) {
  error_ = MapError::kNone;
  if (nav == nullptr || !nav->initialised_) {
    return Fail(&error_, MapError::kNotInitialised, "load before PirfNav::Init");
  }
  Loader loader(source, buffer_, kBufferBytes, nav->config_, &nav->map_, &nav->virtual_,
                &nav->window_, &error_);
  PIRFNAV_TRY(loader.Scan());
  PIRFNAV_TRY(loader.Parse());  // checks only
  loader.commit = true;
  const Status filled = loader.Parse();
  if (!filled.ok()) {
    nav->Reset();
    return Fail(&error_, MapError::kChangedWhileLoading,
                "the file changed between check and fill; map reset (%s)", filled.message());
  }
  nav->last_frame_ = loader.last_frame;
  nav->frames_processed_ = loader.frames_processed;
  nav->last_window_ = loader.last_window;
  // Derived caches start over; they rebuild to the same state.
  if (loader.have_counters) {
    nav->forgetting_.RestoreCounters(loader.counters[0], loader.counters[1], loader.counters[2]);
  } else {
    nav->forgetting_.ResetCounters();
  }
  nav->detector_.InvalidateVirtualCache();
  nav->detector_.RestoreTrack(nav->map_, nav->last_frame_);
  if (loader.have_track_head) nav->detector_.RestoreTrackHead(loader.track_head);
  nav->compact_matcher_.Reset();
  stats_.bytes = source.size();
  stats_.locations = nav->map_.size();
  stats_.pirfs = nav->map_.stored_pirfs();
  stats_.last_frame = nav->last_frame_;
  return Status::Ok();
}

Status MapFile::Load(const char* path, PirfNav* nav) {
  error_ = MapError::kNone;
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    error_ = MapError::kIo;
    return Status::Error(e == ENOENT ? StatusCode::kNotFound : StatusCode::kInternal,
                         "map i/o error: cannot open %s: %s", path, std::strerror(e));
  }
  FdSource source(fd);
  const Status s = LoadFrom(source, nav);
  ::close(fd);
  return s;
}

Status MapFile::LoadFromMemory(const void* data, std::size_t bytes, PirfNav* nav) {
  MemorySource source(data, bytes);
  return LoadFrom(source, nav);
}

}  // namespace pirfnav
