/*
 * pp_error.c — the per-thread error record behind PP_CHECK / PP_CALL (see error.h).
 *
 * The message is what the user reads (input errors already carry FILE:LINE:COL); the
 * traceback lists the code locations the error passed through, innermost first, and is
 * printed only when asked for (PERIPORO_TRACE=1 or a non-input error).
 */
#define _DEFAULT_SOURCE
#include "periporo/error.h"

#include <sys/mman.h>

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MSG_MAX 2048
#define TRACE_MAX 4096

static _Thread_local int err_code;
static _Thread_local char err_msg[MSG_MAX];
static _Thread_local char err_trace[TRACE_MAX];

/* Append one "  in func (file:line)" line, silently truncating when the buffer is full. */
static void trace_append(const char *file, int line, const char *func) {
  size_t used = strlen(err_trace);
  if (used + 1 >= TRACE_MAX) return;
  snprintf(err_trace + used, TRACE_MAX - used, "  in %s (%s:%d)\n", func, file, line);
}

int pp_error_set(int code, const char *file, int line, const char *func, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err_msg, MSG_MAX, fmt, ap);
  va_end(ap);
  /* a message is one line: control characters quoted from the input (a newline or carriage
   * return inside a scene value or a --set) become '?' */
  for (char *c = err_msg; *c; ++c)
    if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = '?';
  err_code = code;
  err_trace[0] = '\0';
  trace_append(file, line, func);
  return code;
}

int pp_error_trace(int code, const char *file, int line, const char *func) {
  if (err_code == 0) { /* a callee returned an error without recording one: say so */
    err_code = code;
    snprintf(err_msg, MSG_MAX, "%s (no message recorded)", pp_error_name(code));
  }
  trace_append(file, line, func);
  return code;
}

const char *pp_error_message(void) { return err_msg; }
const char *pp_error_traceback(void) { return err_trace; }
int pp_error_code(void) { return err_code; }

void pp_error_clear(void) {
  err_code = 0;
  err_msg[0] = '\0';
  err_trace[0] = '\0';
}

const char *pp_error_name(int code) {
  switch (code) {
    case PP_OK: return "ok";
    case PP_ERR_INPUT: return "input error";
    case PP_ERR_NOMEM: return "out of memory";
    case PP_ERR_IO: return "i/o error";
    case PP_ERR_OVERFLOW: return "size overflow";
    case PP_ERR_NUMERIC: return "numerical failure";
    case PP_ERR_NOT_SPD: return "matrix not positive definite";
    case PP_ERR_INTERNAL: return "internal error";
    case PP_ERR_INTERRUPTED: return "interrupted";
    default: return "unknown error";
  }
}

int pp_mul_size(size_t a, size_t b, size_t *out, const char *what) {
  if (a != 0 && b > SIZE_MAX / a) {
    return pp_error_set(PP_ERR_OVERFLOW, __FILE__, __LINE__, __func__,
                        "%s: %zu x %zu does not fit in memory addressing", what, a, b);
  }
  *out = a * b;
  return 0;
}

/* Large arrays are aligned to 2 MiB and advised as transparent huge pages: first touch of
 * a bond array then costs one fault per 2 MiB instead of one per 4 KiB (measured: page
 * faults were half the neighbour-search time of a 10^6-point block with 4 KiB pages). */
#define HUGE_MIN ((size_t)8 << 20)
#define HUGE_ALIGN ((size_t)2 << 20)

static int alloc_impl(size_t count, size_t size, void **out, const char *what, int zero) {
  size_t bytes;
  *out = NULL;
  PP_CALL(pp_mul_size(count, size, &bytes, what));
  size_t align = bytes >= HUGE_MIN ? HUGE_ALIGN : 64u;
  /* aligned_alloc needs a size that is a multiple of the alignment */
  size_t rounded = (bytes + align - 1) & ~(align - 1);
  if (rounded < bytes) return pp_mul_size(SIZE_MAX, 2, &bytes, what);
  if (rounded == 0) rounded = 64;
  void *mem = aligned_alloc(align, rounded);
  PP_CHECK(mem != NULL, PP_ERR_NOMEM, "out of memory for %s (%zu bytes)", what, rounded);
#ifdef MADV_HUGEPAGE
  if (align == HUGE_ALIGN) madvise(mem, rounded, MADV_HUGEPAGE); /* advice only: ignore failure */
#endif
  if (zero) memset(mem, 0, rounded);
  *out = mem;
  return 0;
}

int pp_alloc(size_t count, size_t size, void **out, const char *what) {
  return alloc_impl(count, size, out, what, 1);
}

int pp_alloc_raw(size_t count, size_t size, void **out, const char *what) {
  return alloc_impl(count, size, out, what, 0);
}

double pp_wtime(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
