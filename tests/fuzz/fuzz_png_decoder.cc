// libFuzzer harness: PNG files through FileSource and ImageDecoder
// (see image_file_harness.h for the input layout and what is checked).
#include "image_file_harness.h"

PIRFNAV_IMAGE_FUZZER("png", pirfnav::ImageFormat::kPng)
