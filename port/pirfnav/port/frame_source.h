// One interface for every place frames come from: files, a generated
// sequence, V4L2 and libcamera cameras.
//
// Public non-virtual API over private virtual hooks (as in Pigweed): the
// contract - index bookkeeping, what an error means - lives here once, the
// backends only implement Do...(). No backend allocates per frame: buffers
// are set up in the backend's Open()/Start().
#pragma once

#include "pirfnav/core/image.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

struct Frame {
  GrayImageView image;     // valid until the next call to Next()
  int index = -1;          // position in the input sequence, 0-based
  const char* name = "";   // file name or device id, for messages
  double decode_ms = 0.0;  // time spent reading + decoding + scaling
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Returns the next frame. On a bad frame (corrupt, truncated, too large)
  // returns a non-OK Status whose message names the file, with
  // frame->index set to the index that frame occupies: the caller counts it
  // as skipped and calls Next() again. kOutOfRange means the source ended.
  Status Next(Frame* frame) { return DoNext(frame); }

  // Number of frames if known (files), or -1 (cameras).
  int size() const { return DoSize(); }

 private:
  virtual Status DoNext(Frame* frame) = 0;
  virtual int DoSize() const { return -1; }
};

}  // namespace pirfnav
