/*
 * t101-units — pp_units_parse: conversions to SI, dimension checks, unknown units, junk.
 *
 * Conversions are compared exactly where the unit divides by an exact power of ten (the
 * parser divides by 1000 for "mm" rather than multiplying by 1e-3), otherwise to 1e-15
 * relative.  Error cases check both the return code and the words of the "why" text.
 */
#include <math.h>

#include "check.h"
#include "periporo/error.h"
#include "periporo/scene.h"

static const pp_dim NONE = {0, 0, 0, 0}, LEN = {0, 1, 0, 0}, TIME = {0, 0, 1, 0},
                    PRES = {1, -1, -2, 0}, VEL = {0, 1, -1, 0}, RHO = {1, -3, 0, 0},
                    GC = {1, 0, -2, 0}, VISC = {1, -1, -1, 0}, ACC = {0, 1, -2, 0},
                    TEMP = {0, 0, 0, 1};

/** Parse and compare to `want` (relative tolerance rel; 0 = exact). */
static void ok(const char *text, pp_dim dim, double want, double rel) {
  double v = -12345.0;
  char why[512] = "";
  int rc = pp_units_parse(text, dim, &v, why, sizeof why);
  CHECK(rc == 0, "'%s' failed: %s", text, why);
  if (rel == 0)
    CHECK(v == want, "'%s' -> %.17g, want %.17g", text, v, want);
  else
    CHECK(fabs(v - want) <= rel * fabs(want), "'%s' -> %.17g, want %.17g", text, v, want);
}

/** Parse must fail and the reason must contain `needle`. */
static void bad(const char *text, pp_dim dim, const char *needle) {
  double v = -12345.0;
  char why[512] = "";
  int rc = pp_units_parse(text, dim, &v, why, sizeof why);
  CHECK(rc == PP_ERR_INPUT, "'%s' should fail, got rc %d (value %g)", text, rc, v);
  CHECK(v == -12345.0, "'%s': output touched on failure", text);
  CHECK_CONTAINS(why, needle);
  CHECK(strchr(why, ';') != NULL, "'%s': reason has no remedy: %s", text, why);
}

int main(void) {
  /* --- conversions named in the brief */
  ok("2 mm", LEN, 0.002, 0);
  ok("70e4 kPa", PRES, 7e8, 0);
  ok("10 nm/s", VEL, 1e-8, 0);
  ok("6 hr", TIME, 21600, 0);
  ok("1 day", TIME, 86400, 0);
  ok("2000 kg/m^3", RHO, 2000, 0);
  ok("2 g/cm^3", RHO, 2000, 1e-15);
  ok("10 J/m^2", GC, 10, 0);
  ok("1e-3 Pa*s", VISC, 1e-3, 0);
  ok("1e-3 Pa s", VISC, 1e-3, 0);
  ok("50 %", NONE, 0.5, 0);
  ok("50%", NONE, 0.5, 0);
  ok("4mm", LEN, 0.004, 0);
  ok("300 mm", LEN, 0.3, 0); /* exact: 300 / 1000, not 300 * 1e-3 */
  /* --- more units and spellings */
  ok("2", LEN, 2, 0);              /* bare number is SI */
  ok("  -1.5e2  ", PRES, -150, 0); /* blanks around, sign, exponent */
  ok("1.5 km", LEN, 1500, 0);
  ok("3 cm", LEN, 0.03, 0);
  ok("7 um", LEN, 7e-6, 0);
  ok("7 \xc2\xb5m", LEN, 7e-6, 0);
  ok("7 \xce\xbcm", LEN, 7e-6, 0);
  ok("250 ms", TIME, 0.25, 0);
  ok("2 min", TIME, 120, 0);
  ok("2 h", TIME, 7200, 0);
  ok("2.2 GPa", PRES, 2.2e9, 0);
  ok("3 MPa", PRES, 3e6, 0);
  ok("9.81 m/s^2", ACC, 9.81, 0);
  ok("9.81 m*s^-2", ACC, 9.81, 0);
  ok("5 kN/m", GC, 5000, 0);
  ok("293.15 K", TEMP, 293.15, 0);
  ok("1 kg m^-3", RHO, 1, 0);
  ok("2 mm/hr", VEL, 0.002 / 3600, 1e-15);

  /* --- wrong dimension: named in words, with an example of the right one */
  bad("2 kPa", LEN, "'2 kPa' is a pressure but this key needs a length; write e.g. '2 mm'");
  bad("6 hr", PRES, "is a time but this key needs a pressure");
  bad("10 nm/s", LEN, "is a velocity");
  bad("50 %", LEN, "dimensionless");
  bad("2 mm", NONE, "needs a plain number");
  bad("1 kg/m^2", RHO, "a quantity in kg m^-2");
  bad("1 m/s", GC, "fracture energy (J/m^2)");
  /* --- unknown units list the known ones */
  bad("2 mmm", LEN, "unknown unit 'mmm'");
  bad("2 mmm", LEN, "known units: m, km, cm, mm");
  bad("3 parsecs", LEN, "unknown unit 'parsecs'");
  bad("1 kPa/furlong", PRES, "unknown unit 'furlong'");
  /* --- junk, malformed units */
  bad("abc", LEN, "'abc' is not a number; write a length such as '2 mm'");
  bad("", LEN, "empty value");
  bad("   ", TIME, "empty value");
  bad("2 mm!", LEN, "unexpected '!'");
  bad("2 mm 3", LEN, "unexpected '3'");
  bad("2 m3", LEN, "a power without '^'");
  bad("2 m^", LEN, "needs a whole power");
  bad("2 m^99", LEN, "too large");
  bad("2 kg/", RHO, "ends with '/'");
  bad("2 %/s", NONE, "must stand alone");
  bad("2 m%", LEN, "must stand alone");
  bad("1..2 m", LEN, "unexpected '.'");
  /* --- not finite, or not decimal */
  bad("nan", LEN, "not a finite");
  bad("inf", LEN, "not a finite");
  bad("-infinity s", TIME, "not a finite");
  bad("1e999 m", LEN, "not a finite number");
  bad("0x10 m", LEN, "not a finite decimal");
  bad("1e308 km", LEN, "too large");
  /* --- null arguments are refused, not dereferenced */
  double v = 0;
  CHECK(pp_units_parse(NULL, LEN, &v, NULL, 0) == PP_ERR_INPUT, "NULL text");
  CHECK(pp_units_parse("1 m", LEN, NULL, NULL, 0) == PP_ERR_INPUT, "NULL out");
  /* a tiny reason buffer is truncated, never overrun */
  char tiny[8];
  CHECK(pp_units_parse("2 kPa", LEN, &v, tiny, sizeof tiny) == PP_ERR_INPUT, "tiny buffer");
  CHECK(strlen(tiny) == 7, "tiny buffer holds '%s'", tiny);
  /* the error record is not touched by pp_units_parse */
  pp_error_clear();
  pp_units_parse("2 kPa", LEN, &v, NULL, 0);
  CHECK(pp_error_code() == 0, "error record set: %s", pp_error_message());
  return check_status("t101-units");
}
