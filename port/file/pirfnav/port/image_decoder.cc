// Format dispatch plus the JPEG (libjpeg-turbo, libjpeg API) and PNG
// (libpng simplified API) decoders.
//
// Allocation. JPEG: libjpeg asks for all its per-image working memory
// through the method table cinfo->mem (struct jpeg_memory_mgr, libjpeg.txt
// "Memory management"; jmemmgr.c is the default). After
// jpeg_create_decompress we point alloc_small, alloc_large, alloc_sarray,
// alloc_barray and free_pool at our own functions, which serve every
// JPOOL_IMAGE request from an arena made once in ImageDecoder::Init() and
// reset it when libjpeg frees that pool (at the end of each image, also
// after an error). JPOOL_PERMANENT (the decompressor itself, made once)
// stays with libjpeg's allocator, except the DQT/DHT tables of each file,
// which go to a small fixed region of the arena (see StartJpegFile). So a
// sequential JPEG -- baseline or extended, any sampling, restart markers --
// decodes with no heap allocation. Not covered: progressive and multi-scan
// JPEGs keep whole-image coefficient arrays ("virtual arrays"), which
// jmemmgr.c's realize_virt_arrays allocates by calling its own allocator
// directly, not through the method table; they malloc per image, and our
// free_pool hook chains to libjpeg's so that memory is still freed. A JPEG
// whose working memory does not fit the arena (one wider than Init's limit)
// fails with kResourceExhausted: no hidden fallback to the heap.
//
// libpng's simplified API has no persistent handle: every image creates and
// frees its png_struct. Both are bounded by the size checks done first.
//
// Errors. libjpeg reports a fatal error by calling err->error_exit, which
// must not return (the default prints and calls exit()). Ours longjmps back
// to the setjmp in the one small function that made the libjpeg call
// (CreateDecompressor, ReadJpegHeader, ReadJpegPixels). longjmp skips C++
// destructors, so everything it unwinds -- those functions, libjpeg's C
// frames and our callbacks -- holds only trivially destructible locals,
// and nothing modified after setjmp is read after the jump (no volatile
// needed). With -fno-exceptions this is the only way out of libjpeg.
// libpng reports errors by longjmp too; png_image_* catch that internally
// (png_safe_execute), so no setjmp appears for PNG.
#include "pirfnav/port/image_decoder.h"

#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE and size_t declared first
#include <cstring>
#include <new>

#include <jerror.h>
#include <jpeglib.h>

namespace pirfnav {
namespace {

Status CheckSize(const char* name, const char* format, std::uint64_t width,
                 std::uint64_t height, const DecodeLimits& limits,
                 std::size_t capacity, std::uint64_t bytes_per_pixel = 1) {
  if (width == 0 || height == 0) {
    return Status::Error(StatusCode::kDataLoss, "%s: %s header gives empty size",
                         name, format);
  }
  if (width > static_cast<std::uint64_t>(limits.max_width) ||
      height > static_cast<std::uint64_t>(limits.max_height)) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %s image %llux%llu exceeds limit %dx%d", name,
                         format, static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height),
                         limits.max_width, limits.max_height);
  }
  if (width * height * bytes_per_pixel > capacity) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "%s: %s image %llux%llu exceeds buffer of %zu bytes",
                         name, format, static_cast<unsigned long long>(width),
                         static_cast<unsigned long long>(height), capacity);
  }
  return Status::Ok();
}


// ---- JPEG --------------------------------------------------------------

// Every object is rounded up to, and aligned on, 32 bytes, as jmemmgr.c
// does with its ALIGN_SIZE: libjpeg-turbo's SIMD code (AVX2, NEON) uses
// 32-byte aligned loads and stores and may touch an object's bytes up to
// the next 32-byte boundary. 32 is ALIGN_SIZE in SIMD builds (Debian's on
// x86-64 and arm64), sizeof(double) without SIMD, so it suits either.
constexpr std::size_t kAlign = 32;
// alloc_sarray rows: jmemmgr.c rounds each row up to 2 * ALIGN_SIZE samples
// so that the 2x upsamplers may run one vector past the row's end.
constexpr std::size_t kRowAlign = 2 * kAlign;
// A progressive JPEG may have any number of scans, each a full pass over
// the image's coefficients: a few KB of input can cost minutes (a "scan
// bomb"). TurboJPEG's TJFLAG_LIMITSCANS (which this decoder used before)
// stops at 500; so do we.
constexpr int kMaxScans = 500;
// Rows handed to one jpeg_read_scanlines call; libjpeg returns at most its
// rec_outbuf_height (<= 4) anyway.
constexpr int kRowBatch = 16;

// Arena for JPOOL_IMAGE, sized from the widest JPEG the decoder takes:
//
//   image bytes = kArenaFixedBytes + kArenaBytesPerColumn * ceil64(width)
//
// The per-column part is libjpeg's strip buffers: the main controller keeps
// one iMCU row of every component (v_samp * 8 sample rows; 10/8 of that
// when an upsampler needs context rows), and luma gets an upsampling buffer
// when it is not the most finely sampled component -- all of it sized by
// the width, none by the height. With at most 10 blocks in an MCU
// (D_MAX_BLOCKS_IN_MCU) the worst sampling is luma 1x2 with chroma 1x4:
// measured 104 bytes per column plus 13.9 KB fixed (Huffman lookup tables,
// IDCT multipliers, range-limit table, controllers), 20.5 KB at width 16,
// 80.4 KB at 640 and 439.8 KB at 4096; 4:2:0 takes 26.7 KB and 4:2:2
// 21.5 KB at 640 (libjpeg-turbo 2.1.5, x86-64). The margin, at least
// 18.9 KB + 8 bytes per column, covers what those test images did not
// allocate (RGB-coded JPEGs' RGB->gray tables, 6 KB; arithmetic coding's
// statistics) and MCU rounding of odd widths. Tested at the extremes in
// tests/port_file ("JPEG working memory fits the arena ...").
constexpr std::size_t kArenaFixedBytes = std::size_t{32} << 10;
constexpr std::size_t kArenaBytesPerColumn = 112;

std::size_t RoundUp(std::size_t n, std::size_t to) {
  return (n + to - 1) / to * to;
}

// Colour output (DecodeRgb) needs more of the arena than luma: the
// YCbCr->RGB tables (6 KB) and a row buffer per upsampled chroma component
// (up to 2 x v_samp rows of the width each), so an arena sized for colour
// adds this on top of the figures above.
constexpr std::size_t kRgbArenaFixedBytes = std::size_t{16} << 10;
constexpr std::size_t kRgbArenaBytesPerColumn = 32;

std::size_t JpegImageArenaBytes(int max_width, bool rgb) {
  const std::size_t columns = RoundUp(static_cast<std::size_t>(max_width), 64);
  std::size_t bytes = kArenaFixedBytes + kArenaBytesPerColumn * columns;
  if (rgb) bytes += kRgbArenaFixedBytes + kRgbArenaBytesPerColumn * columns;
  return bytes;
}

// The tables one file can define: 4 quantization tables, 4 DC and 4 AC
// Huffman tables (NUM_QUANT_TBLS, NUM_HUFF_TBLS). libjpeg allocates a slot's
// table the first time it is filled (by DQT/DHT, or with the standard
// Huffman tables when a file has none, as MJPEG frames often do).
constexpr std::size_t kTableRegionBytes =
    4 * ((sizeof(JQUANT_TBL) + kAlign - 1) / kAlign * kAlign) +
    8 * ((sizeof(JHUFF_TBL) + kAlign - 1) / kAlign * kAlign);

// A bump allocator over part of the arena.
struct Region {
  unsigned char* begin = nullptr;
  unsigned char* next = nullptr;
  unsigned char* end = nullptr;
};

enum class JpegStop : unsigned char { kNone, kError, kWarning, kArena, kScans };

}  // namespace

struct JpegDecoderState {
  ~JpegDecoderState() {
    if (cinfo.mem != nullptr) jpeg_destroy_decompress(&cinfo);
  }

  jpeg_decompress_struct cinfo;
  jpeg_error_mgr err;
  jpeg_progress_mgr progress;
  std::jmp_buf jump;
  // Why libjpeg was stopped, and its message (format_message).
  JpegStop stop;
  char message[JMSG_LENGTH_MAX];
  // True while a file is decoded: permanent table requests go to `tables`.
  bool decoding;
  // libjpeg's own methods: the JPOOL_PERMANENT requests go there, and
  // free_pool is chained to so that whatever libjpeg allocated itself (the
  // virtual arrays) is freed.
  void* (*alloc_small)(j_common_ptr, int, std::size_t);
  void* (*alloc_large)(j_common_ptr, int, std::size_t);
  JSAMPARRAY (*alloc_sarray)(j_common_ptr, int, JDIMENSION, JDIMENSION);
  JBLOCKARRAY (*alloc_barray)(j_common_ptr, int, JDIMENSION, JDIMENSION);
  void (*free_pool)(j_common_ptr, int);
  // The arena: `tables` then `image`, 32-byte aligned.
  std::unique_ptr<unsigned char[]> arena;
  std::size_t arena_bytes;  // allocated, alignment slack included
  Region tables;
  Region image;  // JPOOL_IMAGE; emptied by free_pool(JPOOL_IMAGE)
};

namespace {

JpegDecoderState* StateOf(j_common_ptr cinfo) {
  return static_cast<JpegDecoderState*>(cinfo->client_data);
}

// Back to the setjmp of the running Create/Read function.
[[noreturn]] void StopJpeg(JpegDecoderState* j, JpegStop why) {
  if (j->stop == JpegStop::kNone) j->stop = why;
  std::longjmp(j->jump, 1);
}

[[noreturn]] void JpegErrorExit(j_common_ptr cinfo) {
  JpegDecoderState* j = StateOf(cinfo);
  (*cinfo->err->format_message)(cinfo, j->message);
  StopJpeg(j, JpegStop::kError);
}

// Warnings (msg_level -1) stop the decode: libjpeg-turbo reports a
// truncated or damaged stream only as a warning ("Premature end of JPEG
// file", "Corrupt JPEG data: ...") and carries on, padding with gray, and
// a half-gray frame must not reach the map (TurboJPEG's
// TJFLAG_STOPONWARNING did the same). Trace messages (msg_level >= 0) are
// dropped. Nothing is ever printed.
// One warning is not damage: bytes between the last scan and the end
// marker ("N extraneous bytes before marker 0xd9"). Many UVC webcams pad
// their MJPEG frames so; libjpeg only sees them after the scan has ended,
// when every MCU is decoded, so the image is whole. Stopping there would
// drop every frame of such a camera. Extraneous bytes before any other
// marker (RSTn, a second SOS) lie inside the image data: still a stop.
void JpegEmitMessage(j_common_ptr cinfo, int msg_level) {
  if (msg_level >= 0) return;
  if (cinfo->err->msg_code == JWRN_EXTRANEOUS_DATA && cinfo->err->msg_parm.i[1] == 0xD9) {
    return;
  }
  JpegDecoderState* j = StateOf(cinfo);
  (*cinfo->err->format_message)(cinfo, j->message);
  StopJpeg(j, JpegStop::kWarning);
}

void JpegOutputMessage(j_common_ptr) {}

void JpegProgress(j_common_ptr cinfo) {
  JpegDecoderState* j = StateOf(cinfo);
  if (j->cinfo.input_scan_number > kMaxScans) {
    std::snprintf(j->message, sizeof(j->message), "more than %d scans",
                  kMaxScans);
    StopJpeg(j, JpegStop::kScans);
  }
}

void* Take(JpegDecoderState* j, Region* r, std::size_t bytes) {
  const auto room = static_cast<std::size_t>(r->end - r->next);
  // `bytes > room` first, so the rounding cannot overflow.
  if (bytes > room || RoundUp(bytes, kAlign) > room) {
    std::snprintf(j->message, sizeof(j->message), "%zu bytes asked, %zu left",
                  bytes, room);
    StopJpeg(j, JpegStop::kArena);
  }
  void* p = r->next;
  r->next += RoundUp(bytes, kAlign);
  return p;
}

void* ArenaAllocSmall(j_common_ptr cinfo, int pool_id, std::size_t bytes) {
  JpegDecoderState* j = StateOf(cinfo);
  if (pool_id == JPOOL_IMAGE) return Take(j, &j->image, bytes);
  // During a decode the only permanent objects libjpeg makes are tables
  // (jpeg_alloc_quant_table, jpeg_alloc_huff_table); anything else of
  // another size still goes to libjpeg.
  if (j->decoding &&
      (bytes == sizeof(JQUANT_TBL) || bytes == sizeof(JHUFF_TBL))) {
    return Take(j, &j->tables, bytes);
  }
  return j->alloc_small(cinfo, pool_id, bytes);
}

void* ArenaAllocLarge(j_common_ptr cinfo, int pool_id, std::size_t bytes) {
  JpegDecoderState* j = StateOf(cinfo);
  if (pool_id == JPOOL_IMAGE) return Take(j, &j->image, bytes);
  return j->alloc_large(cinfo, pool_id, bytes);
}

// jmemmgr.c's layout: an array of row pointers, then the rows one after
// another, each rounded up to kRowAlign samples (libjpeg splits the rows
// into chunks of at most MAX_ALLOC_CHUNK bytes; in the arena one block
// holds them all). Callers rely only on each row pointer and its padding.
JSAMPARRAY ArenaAllocSarray(j_common_ptr cinfo, int pool_id,
                            JDIMENSION samples_per_row, JDIMENSION rows) {
  JpegDecoderState* j = StateOf(cinfo);
  if (pool_id != JPOOL_IMAGE) {
    return j->alloc_sarray(cinfo, pool_id, samples_per_row, rows);
  }
  const std::size_t stride =
      RoundUp(std::size_t{samples_per_row}, kRowAlign / sizeof(JSAMPLE)) *
      sizeof(JSAMPLE);
  auto* row = static_cast<JSAMPARRAY>(
      Take(j, &j->image, std::size_t{rows} * sizeof(JSAMPROW)));
  auto* data = static_cast<unsigned char*>(Take(j, &j->image, stride * rows));
  for (JDIMENSION r = 0; r < rows; ++r) {
    row[r] = reinterpret_cast<JSAMPROW>(data + r * stride);
  }
  return row;
}

// The same for coefficient blocks; sizeof(JBLOCK) (128) keeps each row
// aligned.
JBLOCKARRAY ArenaAllocBarray(j_common_ptr cinfo, int pool_id,
                             JDIMENSION blocks_per_row, JDIMENSION rows) {
  JpegDecoderState* j = StateOf(cinfo);
  if (pool_id != JPOOL_IMAGE) {
    return j->alloc_barray(cinfo, pool_id, blocks_per_row, rows);
  }
  const std::size_t stride = std::size_t{blocks_per_row} * sizeof(JBLOCK);
  auto* row = static_cast<JBLOCKARRAY>(
      Take(j, &j->image, std::size_t{rows} * sizeof(JBLOCKROW)));
  auto* data = static_cast<unsigned char*>(Take(j, &j->image, stride * rows));
  for (JDIMENSION r = 0; r < rows; ++r) {
    row[r] = reinterpret_cast<JBLOCKROW>(data + r * stride);
  }
  return row;
}

void ArenaFreePool(j_common_ptr cinfo, int pool_id) {
  JpegDecoderState* j = StateOf(cinfo);
  if (pool_id == JPOOL_IMAGE) j->image.next = j->image.begin;
  j->free_pool(cinfo, pool_id);
}

// Makes the decompressor and takes over its memory methods; false when
// libjpeg raised an error (out of memory, library version mismatch).
bool CreateDecompressor(JpegDecoderState* j) {
  j->cinfo.err = jpeg_std_error(&j->err);
  j->err.error_exit = JpegErrorExit;
  j->err.emit_message = JpegEmitMessage;
  j->err.output_message = JpegOutputMessage;
  j->cinfo.client_data = j;  // kept by jpeg_create_decompress
  if (setjmp(j->jump) != 0) return false;
  jpeg_create_decompress(&j->cinfo);
  jpeg_memory_mgr* mem = j->cinfo.mem;
  j->alloc_small = mem->alloc_small;
  j->alloc_large = mem->alloc_large;
  j->alloc_sarray = mem->alloc_sarray;
  j->alloc_barray = mem->alloc_barray;
  j->free_pool = mem->free_pool;
  mem->alloc_small = ArenaAllocSmall;
  mem->alloc_large = ArenaAllocLarge;
  mem->alloc_sarray = ArenaAllocSarray;
  mem->alloc_barray = ArenaAllocBarray;
  mem->free_pool = ArenaFreePool;
  j->progress.progress_monitor = JpegProgress;
  j->cinfo.progress = &j->progress;
  // jpeg_mem_src makes its source manager (a permanent object) on its first
  // call: do that now rather than in the first frame. Nothing is read yet.
  static const unsigned char kSoi[2] = {0xFF, 0xD8};
  jpeg_mem_src(&j->cinfo, kSoi, sizeof(kSoi));
  return true;
}

// A new file starts with no tables, exactly as a fresh decompressor would:
// libjpeg keeps DQT/DHT tables from one image to the next (for abbreviated
// datastreams, libjpeg.txt), so a file that uses a table it never defines
// would otherwise decode with the previous file's -- a JPEG without DQT
// "succeeded" after a good one, one without DHT got the last file's Huffman
// tables instead of the standard ones (found by fuzz_jpeg_decoder). The
// old tables live in `tables`, so dropping the pointers frees them too.
void StartJpegFile(JpegDecoderState* j) {
  for (JQUANT_TBL*& t : j->cinfo.quant_tbl_ptrs) t = nullptr;
  for (JHUFF_TBL*& t : j->cinfo.dc_huff_tbl_ptrs) t = nullptr;
  for (JHUFF_TBL*& t : j->cinfo.ac_huff_tbl_ptrs) t = nullptr;
  j->tables.next = j->tables.begin;
  j->stop = JpegStop::kNone;
  j->message[0] = '\0';
  j->decoding = true;
}

bool ReadJpegHeader(JpegDecoderState* j, const std::uint8_t* file,
                    std::size_t size) {
  if (setjmp(j->jump) != 0) return false;
  jpeg_mem_src(&j->cinfo, file, static_cast<unsigned long>(size));
  jpeg_read_header(&j->cinfo, TRUE);
  return true;
}

// Decodes into `out` (rows `stride` bytes apart); the caller checked that
// it holds output_width x output_height.
bool ReadJpegPixels(JpegDecoderState* j, std::uint8_t* out,
                    std::size_t stride) {
  if (setjmp(j->jump) != 0) return false;
  jpeg_decompress_struct* d = &j->cinfo;
  jpeg_start_decompress(d);
  while (d->output_scanline < d->output_height) {
    JSAMPROW rows[kRowBatch];
    const JDIMENSION want = std::min<JDIMENSION>(
        kRowBatch, d->output_height - d->output_scanline);
    for (JDIMENSION k = 0; k < want; ++k) {
      rows[k] = out + (std::size_t{d->output_scanline} + k) * stride;
    }
    // A memory source never suspends, so 0 rows would loop forever.
    if (jpeg_read_scanlines(d, rows, want) == 0) {
      std::snprintf(j->message, sizeof(j->message), "no progress at row %u",
                    d->output_scanline);
      StopJpeg(j, JpegStop::kError);
    }
  }
  jpeg_finish_decompress(d);
  return true;
}

Status JpegFailure(const JpegDecoderState& j, const char* name, bool header) {
  switch (j.stop) {
    case JpegStop::kArena:
      return Status::Error(
          StatusCode::kResourceExhausted,
          "%s: JPEG needs more working memory than the decoder's %zu-byte "
          "arena sized at Init (%s)",
          name, static_cast<std::size_t>(j.image.end - j.image.begin),
          j.message);
    case JpegStop::kScans:
      return Status::Error(StatusCode::kDataLoss, "%s: JPEG with %s", name,
                           j.message);
    case JpegStop::kWarning:
    case JpegStop::kError:
    case JpegStop::kNone:
      break;
  }
  if (header) {
    return Status::Error(StatusCode::kDataLoss, "%s: bad JPEG header (%s)",
                         name, j.message);
  }
  return Status::Error(StatusCode::kDataLoss, "%s: %s JPEG data (%s)", name,
                       j.stop == JpegStop::kWarning ? "truncated or damaged"
                                                    : "corrupt",
                       j.message);
}

// Luma into `out`, or with `rgb` set the colour view into it (a grayscale
// JPEG then only clears *colour).
Status DecodeJpegFile(JpegDecoderState* j, const std::uint8_t* file,
                      std::size_t size, const char* name,
                      const DecodeLimits& limits, std::size_t capacity,
                      GrayImageSpan* out, RgbImageSpan* rgb, bool* colour) {
  if (!ReadJpegHeader(j, file, size)) return JpegFailure(*j, name, true);
  jpeg_decompress_struct* d = &j->cinfo;
  if (rgb != nullptr) {
    *colour = false;
    if (d->jpeg_color_space == JCS_GRAYSCALE) return Status::Ok();
  }
  PIRFNAV_TRY(CheckSize(name, "JPEG", d->image_width, d->image_height, limits,
                        capacity, rgb != nullptr ? 3 : 1));
  if (d->jpeg_color_space == JCS_CMYK || d->jpeg_color_space == JCS_YCCK) {
    // libjpeg has no CMYK -> gray conversion.
    return Status::Error(StatusCode::kInvalidArgument,
                         "%s: CMYK JPEG not supported", name);
  }
  // The colour view: libjpeg's YCbCr->RGB (or RGB) output, the header's
  // defaults otherwise (JDCT_ISLOW, fancy upsampling).
  if (rgb != nullptr) {
    d->out_color_space = JCS_RGB;
    const std::size_t rgb_stride = 3 * std::size_t{d->image_width};
    if (!ReadJpegPixels(j, rgb->data, rgb_stride)) return JpegFailure(*j, name, false);
    rgb->width = static_cast<int>(d->output_width);
    rgb->height = static_cast<int>(d->output_height);
    rgb->stride = static_cast<std::ptrdiff_t>(rgb_stride);
    *colour = true;
    return Status::Ok();
  }
  // Luma only: libjpeg then skips upsampling and color conversion of the
  // chroma components. Everything else stays at jpeg_read_header's
  // defaults (JDCT_ISLOW, fancy upsampling, no scaling), as TurboJPEG set
  // them for TJPF_GRAY, so the pixels are the same as before.
  d->out_color_space = JCS_GRAYSCALE;
  const std::size_t stride = d->image_width;
  if (!ReadJpegPixels(j, out->data, stride)) return JpegFailure(*j, name, false);
  out->width = static_cast<int>(d->output_width);
  out->height = static_cast<int>(d->output_height);
  out->stride = static_cast<std::ptrdiff_t>(stride);
  return Status::Ok();
}

Status DecodeJpeg(JpegDecoderState* j, const std::uint8_t* file,
                  std::size_t size, const char* name,
                  const DecodeLimits& limits, std::size_t capacity,
                  GrayImageSpan* out, RgbImageSpan* rgb = nullptr,
                  bool* colour = nullptr) {
  StartJpegFile(j);
  const Status s =
      DecodeJpegFile(j, file, size, name, limits, capacity, out, rgb, colour);
  // Back to the start state whatever happened (after jpeg_finish_decompress
  // it is a no-op): a failed decode otherwise leaves the decompressor
  // mid-stream, and TurboJPEG 2.1, which did not abort after a header
  // error, failed every later JPEG with "Unsupported marker type" after one
  // such file (found by fuzz_jpeg_decoder). Frees the image pool, i.e.
  // empties the arena.
  jpeg_abort_decompress(&j->cinfo);
  j->decoding = false;
  return s;
}

// Luma into `out`, or with `rgb` set the colour view (a gray PNG only
// clears *colour).
Status DecodePng(const std::uint8_t* file, std::size_t size, const char* name,
                 const DecodeLimits& limits, std::size_t capacity,
                 GrayImageSpan* out, RgbImageSpan* rgb = nullptr,
                 bool* colour = nullptr) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, file, size)) {
    // On failure libpng has already freed image.opaque.
    return Status::Error(StatusCode::kDataLoss, "%s: bad PNG header (%s)", name,
                         image.message);
  }
  if (rgb != nullptr) {
    *colour = false;
    if ((image.format & PNG_FORMAT_FLAG_COLOR) == 0) {
      png_image_free(&image);
      return Status::Ok();
    }
  }
  Status size_ok = CheckSize(name, "PNG", image.width, image.height, limits,
                             capacity, rgb != nullptr ? 3 : 1);
  if (!size_ok.ok()) {
    png_image_free(&image);
    return size_ok;
  }
  if (rgb != nullptr) {
    image.format = PNG_FORMAT_RGB;
    const png_color black = {0, 0, 0};
    const auto w = static_cast<int>(image.width);
    const auto h = static_cast<int>(image.height);
    if (!png_image_finish_read(&image, &black, rgb->data,
                               static_cast<png_int_32>(3 * w), nullptr)) {
      return Status::Error(StatusCode::kDataLoss,
                           "%s: corrupt or truncated PNG (%s)", name,
                           image.message);
    }
    rgb->width = w;
    rgb->height = h;
    rgb->stride = 3 * static_cast<std::ptrdiff_t>(w);
    *colour = true;
    return Status::Ok();
  }
  // Color PNGs are reduced to gray by libpng (gamma-correct, so slightly
  // different from the PPM path's BT.601 on encoded values).
  image.format = PNG_FORMAT_GRAY;
  // Without a background libpng composites alpha onto whatever the buffer
  // held before; black keeps transparent pixels deterministic.
  const png_color background = {0, 0, 0};
  const auto width = static_cast<int>(image.width);
  const auto height = static_cast<int>(image.height);
  if (!png_image_finish_read(&image, &background, out->data,
                             static_cast<png_int_32>(width), nullptr)) {
    return Status::Error(StatusCode::kDataLoss,
                         "%s: corrupt or truncated PNG (%s)", name,
                         image.message);
  }
  out->width = width;
  out->height = height;
  out->stride = width;
  return Status::Ok();
}

}  // namespace

ImageFormat DetectImageFormat(const std::uint8_t* data, std::size_t size) {
  static constexpr std::uint8_t kPngMagic[8] = {0x89, 'P',  'N',  'G',
                                                0x0D, 0x0A, 0x1A, 0x0A};
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) {
    return ImageFormat::kJpeg;
  }
  if (size >= 8 && std::memcmp(data, kPngMagic, 8) == 0) {
    return ImageFormat::kPng;
  }
  // "P1".."P7" then whitespace; a text file starting with "P" plus a digit
  // and a space would pass here and fail in DecodePnm, which is fine.
  if (size >= 3 && data[0] == 'P' && data[1] >= '1' && data[1] <= '7' &&
      (data[2] == ' ' || data[2] == '\t' || data[2] == '\n' ||
       data[2] == '\r' || data[2] == '#')) {
    return ImageFormat::kPnm;
  }
  return ImageFormat::kUnknown;
}

ImageDecoder::ImageDecoder() = default;
ImageDecoder::~ImageDecoder() = default;

Status ImageDecoder::Init(const DecodeLimits& jpeg_limits, bool rgb) {
  if (jpeg_limits.max_width < 1 || jpeg_limits.max_width > 65535 ||
      jpeg_limits.max_height < 1 || jpeg_limits.max_height > 65535) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "ImageDecoder: JPEG limit %dx%d outside 1..65535",
                         jpeg_limits.max_width, jpeg_limits.max_height);
  }
  if (jpeg_ == nullptr) {
    std::unique_ptr<JpegDecoderState> j(new (std::nothrow) JpegDecoderState());
    if (j == nullptr) {
      return Status::Error(StatusCode::kResourceExhausted,
                           "ImageDecoder: cannot allocate the JPEG decoder");
    }
    if (!CreateDecompressor(j.get())) {
      return Status::Error(StatusCode::kInternal,
                           "ImageDecoder: jpeg_create_decompress failed (%s)",
                           j->message);
    }
    jpeg_ = std::move(j);
  }
  JpegDecoderState* j = jpeg_.get();
  const std::size_t image_bytes = JpegImageArenaBytes(jpeg_limits.max_width, rgb);
  if (static_cast<std::size_t>(j->image.end - j->image.begin) >= image_bytes) {
    return Status::Ok();
  }
  // Free the old arena first: no 2x peak when it grows.
  j->arena.reset();
  j->arena_bytes = 0;
  j->tables = Region{};
  j->image = Region{};
  const std::size_t total = kTableRegionBytes + image_bytes + kAlign - 1;
  j->arena.reset(new (std::nothrow) unsigned char[total]);
  if (j->arena == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "ImageDecoder: cannot allocate the %zu-byte JPEG arena",
                         total);
  }
  j->arena_bytes = total;
  const auto address = reinterpret_cast<std::uintptr_t>(j->arena.get());
  unsigned char* base = j->arena.get() + (RoundUp(address, kAlign) - address);
  j->tables = Region{base, base, base + kTableRegionBytes};
  base += kTableRegionBytes;
  j->image = Region{base, base, base + image_bytes};
  return Status::Ok();
}

std::size_t ImageDecoder::memory_bytes() const {
  return jpeg_ != nullptr ? sizeof(JpegDecoderState) + jpeg_->arena_bytes : 0;
}

Status ImageDecoder::Decode(const std::uint8_t* file, std::size_t size,
                            const char* name, const DecodeLimits& limits,
                            std::size_t capacity, GrayImageSpan* out) {
  switch (DetectImageFormat(file, size)) {
    case ImageFormat::kPnm:
      return DecodePnm(file, size, name, limits, capacity, out);
    case ImageFormat::kJpeg:
      if (jpeg_ == nullptr) {
        return Status::Error(StatusCode::kFailedPrecondition,
                             "%s: ImageDecoder::Init() not called", name);
      }
      return DecodeJpeg(jpeg_.get(), file, size, name, limits, capacity, out);
    case ImageFormat::kPng:
      return DecodePng(file, size, name, limits, capacity, out);
    case ImageFormat::kUnknown:
      break;
  }
  return Status::Error(StatusCode::kInvalidArgument,
                       "%s: not a PGM/PPM, JPEG or PNG file", name);
}

Status ImageDecoder::DecodeRgb(const std::uint8_t* file, std::size_t size,
                               const char* name, const DecodeLimits& limits,
                               std::size_t capacity, RgbImageSpan* out,
                               bool* colour) {
  bool local = false;
  bool* is_colour = colour != nullptr ? colour : &local;
  *is_colour = false;
  switch (DetectImageFormat(file, size)) {
    case ImageFormat::kPnm:
      return DecodePnmRgb(file, size, name, limits, capacity, out, is_colour);
    case ImageFormat::kJpeg:
      if (jpeg_ == nullptr) {
        return Status::Error(StatusCode::kFailedPrecondition,
                             "%s: ImageDecoder::Init() not called", name);
      }
      return DecodeJpeg(jpeg_.get(), file, size, name, limits, capacity,
                        nullptr, out, is_colour);
    case ImageFormat::kPng:
      return DecodePng(file, size, name, limits, capacity, nullptr, out,
                       is_colour);
    case ImageFormat::kUnknown:
      break;
  }
  return Status::Error(StatusCode::kInvalidArgument,
                       "%s: not a PGM/PPM, JPEG or PNG file", name);
}

}  // namespace pirfnav
