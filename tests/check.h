/*
 * tests/check.h — the few assertion helpers every test program uses.
 *
 * A test is a small `main` that runs its checks and returns check_status(): 0 when every
 * check held, 1 otherwise.  Each failed check prints file:line and what was compared, so
 * the meson test log says what broke without a debugger.
 */
#ifndef PERIPORO_TESTS_CHECK_H
#define PERIPORO_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int check_failures_ = 0;
static int check_count_ = 0;

/** Check a condition; on failure print the formatted explanation. */
#define CHECK(cond, ...)                                               \
  do {                                                                 \
    ++check_count_;                                                    \
    if (!(cond)) {                                                     \
      ++check_failures_;                                               \
      fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                    \
      fputc('\n', stderr);                                             \
    }                                                                  \
  } while (0)

/** |a - b| <= tol (absolute). */
#define CHECK_NEAR(a, b, tol)                                                     \
  CHECK(fabs((double)(a) - (double)(b)) <= (tol), "%.17g vs %.17g (tolerance %g)", \
        (double)(a), (double)(b), (double)(tol))

/** Integer equality. */
#define CHECK_EQ(a, b) \
  CHECK((long long)(a) == (long long)(b), "%lld vs %lld", (long long)(a), (long long)(b))

/** `needle` occurs in `hay`. */
#define CHECK_CONTAINS(hay, needle) \
  CHECK(strstr((hay), (needle)) != NULL, "'%s' does not contain '%s'", (hay), (needle))

/** Print a one-line summary and return the exit status. */
static inline int check_status(const char *name) {
  printf("%s: %d checks, %d failed\n", name, check_count_, check_failures_);
  return check_failures_ ? 1 : 0;
}

#endif
