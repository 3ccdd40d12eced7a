// Linked into the allocation-counting test executables in sanitizer builds
// (pirfnav_counting_allocator in tests/CMakeLists.txt).
//
// LeakSanitizer ignores what the dynamic loader allocates by looking at the
// allocating frame: with malloc replaced, that frame is the test's malloc,
// not ld.so, so the scope array dlopen keeps for the process's lifetime
// (OpenCV's plugin loading) is reported as a 280-byte leak, and so are the
// dependency lists dlopen builds for the modules it keeps loaded
// (libcamera's IPA modules: 176 bytes). This names exactly those two glibc
// functions; nothing of ours is suppressed.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:add_to_global_resize\nleak:_dl_map_object_deps\n";
}
