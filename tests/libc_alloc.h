// The allocator behind the allocation-counting tests' replacement malloc
// & co. Normally glibc's, under its internal __libc_* names. Under ASan
// (PIRFNAV_SANITIZE) the heap belongs to the sanitizer runtime: memory from
// glibc's allocator would reach ASan's free (strdup and the like allocate
// inside the runtime), so the replacements forward to ASan's own entry
// points instead, which it exports as __interceptor_*. The macros keep each
// test's hooks unchanged; include this before declaring them.
#pragma once

#if defined(PIRFNAV_SANITIZE)
#define __libc_malloc __interceptor_malloc
#define __libc_free __interceptor_free
#define __libc_calloc __interceptor_calloc
#define __libc_realloc __interceptor_realloc
#define __libc_memalign __interceptor_memalign
#endif
