/*
 * periporo/error.h — error codes, the error record and checked allocation, shared by every
 * module (the lowest layer: includes nothing of the project).
 *
 * Every fallible function returns an `int`: 0 on success, a negative `pp_err` code on
 * failure (positive values are reserved for warnings).  The message of the most recent
 * failure lives in a per-thread record: `PP_CHECK` writes it, `PP_CALL` propagates the code
 * and appends one traceback line, `pp_error_message()` reads it.  Input errors carry the
 * user-facing text `FILE:LINE:COL: problem; remedy` and cite the input, never the code; the
 * traceback (code locations) is kept apart and printed only on request.
 *
 * Thread-safety: the record is thread-local.  Never set an error inside an OpenMP parallel
 * region: kernels record the first bad index with a reduction and report after the loop.
 */
#ifndef PERIPORO_ERROR_H
#define PERIPORO_ERROR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Error codes (negative).  0 is success. */
typedef enum {
  PP_OK = 0,
  PP_ERR_INPUT = -1,    /**< bad scene, bad command line: the user must change something */
  PP_ERR_NOMEM = -2,    /**< allocation failed */
  PP_ERR_IO = -3,       /**< a file could not be read or written */
  PP_ERR_OVERFLOW = -4, /**< a size does not fit the index type */
  PP_ERR_NUMERIC = -5,  /**< NaN, divergence, no convergence */
  PP_ERR_NOT_SPD = -6,  /**< matrix not positive definite */
  PP_ERR_INTERNAL = -7, /**< broken invariant: a bug */
  PP_ERR_INTERRUPTED = -8 /**< stopped on request (a signal) after writing a checkpoint */
} pp_err;

/**
 * Record an error (message formatted printf-style) and return `code`.
 * @param[in] code  negative pp_err code
 * @param[in] file,line,func  code location for the traceback
 * @return code
 */
int pp_error_set(int code, const char *file, int line, const char *func, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/** Append one traceback line ("  in func (file:line)") and return `code`. */
int pp_error_trace(int code, const char *file, int line, const char *func);

/** The user-facing message of the last error on this thread ("" if none). */
const char *pp_error_message(void);

/** The traceback of the last error on this thread ("" if none). */
const char *pp_error_traceback(void);

/** Code of the last error on this thread (0 if none). */
int pp_error_code(void);

/** Forget the last error. */
void pp_error_clear(void);

/** A short name for a code ("input error", "out of memory", ...). */
const char *pp_error_name(int code);

/** If `cond` is false: record the message and return `code` from the calling function. */
#define PP_CHECK(cond, code, ...)                                               \
  do {                                                                          \
    if (!(cond)) return pp_error_set((code), __FILE__, __LINE__, __func__, __VA_ARGS__); \
  } while (0)

/** Evaluate `expr`; if it returns < 0, append a traceback line and return that code. */
#define PP_CALL(expr)                                                      \
  do {                                                                     \
    int pp_call_rc_ = (expr);                                              \
    if (pp_call_rc_ < 0) return pp_error_trace(pp_call_rc_, __FILE__, __LINE__, __func__); \
  } while (0)

/** Like PP_CALL, but jumps to label `fail` with `rc` set (one cleanup path). */
#define PP_TRY(rc, expr)                                              \
  do {                                                                \
    (rc) = (expr);                                                    \
    if ((rc) < 0) {                                                   \
      pp_error_trace((rc), __FILE__, __LINE__, __func__);             \
      goto fail;                                                      \
    }                                                                 \
  } while (0)

/** Record an error and jump to `fail` with `rc` set. */
#define PP_FAIL(rc, code, ...)                                        \
  do {                                                                \
    (rc) = pp_error_set((code), __FILE__, __LINE__, __func__, __VA_ARGS__); \
    goto fail;                                                        \
  } while (0)

/**
 * Overflow-checked size arithmetic: *out = a * b; returns PP_ERR_OVERFLOW (with a message
 * naming `what`) if the product does not fit size_t.
 */
int pp_mul_size(size_t a, size_t b, size_t *out, const char *what);

/**
 * Allocation aligned to 64 bytes (2 MiB, advised as huge pages, from 8 MiB up) of `count` elements of `size` bytes, zero-filled,
 * overflow-checked; on failure records "out of memory for <what> (N bytes)".
 * Free with free().
 */
int pp_alloc(size_t count, size_t size, void **out, const char *what);

/** As pp_alloc, without zero-filling (for arrays that are written completely first). */
int pp_alloc_raw(size_t count, size_t size, void **out, const char *what);

/** Wall-clock seconds since an arbitrary origin (monotonic clock). */
double pp_wtime(void);

#ifdef __cplusplus
}
#endif
#endif
