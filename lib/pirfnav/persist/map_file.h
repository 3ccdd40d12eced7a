// Persistent map: the whole state of a PirfNav in one file, saved
// atomically and loaded all-or-nothing. Format: persist/FORMAT.md.
//
// Save writes `path`.tmp in the same directory, fsyncs it, renames it over
// `path` and fsyncs the directory, so a power cut leaves the old map or the
// new one, never a mix.
//
// Load checks everything before it changes anything:
//  1. the header (magic, endianness marker, version, length) and every
//     section's CRC-32;
//  2. every section's content, parsed without writing (counts against the
//     capacities of the PirfNav's config, frames increasing, chain links in
//     range, floats finite, one score and one keypoint position per stored
//     PIRF, the config itself field by field);
//  3. only then the same parse again, writing into the stores PirfNav took
//     at Init (no other memory is used); the PIRF index's tree is filled
//     from the INDX section (checked in step 2 to be well formed), or
//     rebuilt from the store for a map without one (see FORMAT.md).
// Any failure in 1-2 returns a Status and leaves the PirfNav as it was.
// Step 3 re-checks as it goes; it can only fail if the file changes in
// place between 2 and 3 (Save never does that: it renames), and then the
// PirfNav is Reset() (empty, not half a map) and DataLoss returned.
//
// MapFile holds the I/O buffer (64 KiB) and the reason of the last
// failure; neither Save nor Load allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/status.h"
#include "pirfnav/persist/byte_io.h"
#include "pirfnav/pirfnav.h"

namespace pirfnav {

// Why a load (or save) failed, finer than the StatusCode.
enum class MapError : unsigned char {
  kNone = 0,
  kIo,              // cannot open / read / write / rename  (NotFound, Internal, ResourceExhausted)
  kBadMagic,        // not a PIRF-Nav map file              (InvalidArgument)
  kVersion,         // format or section version this build does not read (FailedPrecondition)
  kEndianness,      // endianness marker wrong              (DataLoss)
  kTruncated,       // shorter than its header says          (DataLoss)
  kChecksum,        // a header or section CRC-32 mismatch   (DataLoss)
  kMalformed,       // sections or values inconsistent       (DataLoss)
  kConfigMismatch,  // saved with another config             (FailedPrecondition)
  kNotInitialised,  // the PirfNav has not been Init()ed      (FailedPrecondition)
  kChangedWhileLoading,  // file changed between check and fill; map Reset (DataLoss)
};
const char* MapErrorName(MapError error);

struct MapFileStats {
  std::uint64_t bytes = 0;  // file size of the last save or load
  int locations = 0;
  std::uint32_t pirfs = 0;
  int last_frame = -1;
};

class MapFile {
 public:
  // 2: PPOS (each stored PIRF's keypoint position) added. Version-1 files
  // are refused (kVersion), not migrated: they hold no positions, so no
  // closure to their locations could be verified (FORMAT.md).
  static constexpr std::uint32_t kFormatVersion = 3;
  static constexpr std::size_t kBufferBytes = 64 * 1024;

  Status Save(const PirfNav& nav, const char* path);
  Status Load(const char* path, PirfNav* nav);
  // The same checks and effect on a map held in memory (tests, fuzzing).
  Status LoadFromMemory(const void* data, std::size_t bytes, PirfNav* nav);

  MapError last_error() const { return error_; }
  const MapFileStats& stats() const { return stats_; }

 private:
  Status LoadFrom(const persist::ByteSource& source, PirfNav* nav);
  Status SaveToFd(const PirfNav& nav, int fd);

  MapError error_ = MapError::kNone;
  MapFileStats stats_;
  char tmp_path_[4096 + 8] = {};
  alignas(64) std::uint8_t buffer_[kBufferBytes] = {};
};

}  // namespace pirfnav
