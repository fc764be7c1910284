/*
 * pp_units.c — "value [unit]" → SI, and the words the scene messages use for dimensions.
 *
 * Grammar (whitespace optional between number and unit, "4mm" is fine):
 *   text  := number [unit]
 *   unit  := term { ('*' | '/' | ' ') term }      "/" divides by the next term only
 *   term  := symbol ['^' ['+'|'-'] digits]         "kg/m^3", "m/s^2", "Pa*s", "Pa s"
 * The number is read by strtod but must be a finite decimal (no hex, nan, inf).  A bare
 * number is taken as SI.  "%" (= 0.01) must stand alone and is dimensionless.
 *
 * A dimension is the exponent vector (kg, m, s, K).  The parsed unit must carry exactly the
 * dimension the key wants; otherwise the message names both in words ("'2 kPa' is a pressure
 * but this key needs a length; write e.g. '2 mm'").
 *
 * Failure modes: every problem is written to `why` as "problem; remedy"; the error record is
 * left alone (the caller adds the location).  No allocation, no global state: thread-safe.
 */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periporo/error.h"
#include "periporo/scene.h"
#include "pp_units.h"

/* ---------------------------------------------------------------- tables */

/** A unit symbol: its factor to SI and its dimension. */
typedef struct {
  const char *sym;
  double factor;
  pp_dim dim;
} unit_def;

#define L_ \
  { 0, 1, 0, 0 }
#define T_ \
  { 0, 0, 1, 0 }
#define M_ \
  { 1, 0, 0, 0 }
#define P_ \
  { 1, -1, -2, 0 }
#define F_ \
  { 1, 1, -2, 0 }
#define E_ \
  { 1, 2, -2, 0 }
#define K_ \
  { 0, 0, 0, 1 }
#define U_ \
  { 0, 0, 0, 0 }

/* Every unit a scene may write.  "µm" is accepted with the micro sign (U+00B5) and the Greek
 * mu (U+03BC), both UTF-8. */
static const unit_def units[] = {
    {"m", 1.0, L_},     {"km", 1e3, L_},         {"cm", 1e-2, L_},        {"mm", 1e-3, L_},
    {"um", 1e-6, L_},   {"\xc2\xb5m", 1e-6, L_}, {"\xce\xbcm", 1e-6, L_}, {"nm", 1e-9, L_},
    {"s", 1.0, T_},     {"ms", 1e-3, T_},        {"min", 60.0, T_},       {"h", 3600.0, T_},
    {"hr", 3600.0, T_}, {"day", 86400.0, T_},    {"kg", 1.0, M_},         {"g", 1e-3, M_},
    {"Pa", 1.0, P_},    {"kPa", 1e3, P_},        {"MPa", 1e6, P_},        {"GPa", 1e9, P_},
    {"N", 1.0, F_},     {"kN", 1e3, F_},         {"J", 1.0, E_},          {"K", 1.0, K_},
    {"%", 0.01, U_},
};
#define NUNITS ((int)(sizeof units / sizeof units[0]))

/* The list quoted by "unknown unit" messages (the Greek-mu spelling left out). */
static const char known_list[] =
    "m, km, cm, mm, um (\xc2\xb5m), nm, s, ms, min, h, hr, day, kg, g, Pa, kPa, MPa, GPa, N, kN, "
    "J, K, %";

/** A dimension with a name: the words used in messages and a typical value to suggest. */
typedef struct {
  pp_dim dim;
  const char *name;    /* "pressure" */
  const char *phrase;  /* "a pressure" */
  const char *si;      /* "Pa" */
  const char *example; /* "100 kPa" */
} dim_name;

static const dim_name dim_names[] = {
    {U_, "dimensionless", "a plain number (dimensionless)", "", "0.5"},
    {L_, "length", "a length", "m", "2 mm"},
    {T_, "time", "a time", "s", "6 hr"},
    {M_, "mass", "a mass", "kg", "1 kg"},
    {K_, "temperature", "a temperature", "K", "293.15 K"},
    {P_, "pressure", "a pressure", "Pa", "100 kPa"},
    {{0, 1, -1, 0}, "velocity", "a velocity", "m/s", "10 nm/s"},
    {{0, 1, -2, 0}, "acceleration", "an acceleration", "m/s^2", "9.81 m/s^2"},
    {{1, -3, 0, 0}, "density", "a density", "kg/m^3", "2000 kg/m^3"},
    {{1, 0, -2, 0}, "fracture energy (J/m^2)", "a fracture energy (J/m^2)", "J/m^2", "10 J/m^2"},
    {{1, -1, -1, 0}, "viscosity", "a viscosity", "Pa*s", "1e-3 Pa*s"},
    {F_, "force", "a force", "N", "1 kN"},
    {E_, "energy", "an energy", "J", "1 J"},
};
#define NDIMS ((int)(sizeof dim_names / sizeof dim_names[0]))

/** Same exponents in all four base units? */
static bool dim_eq(pp_dim a, pp_dim b) {
  return a.kg == b.kg && a.m == b.m && a.s == b.s && a.K == b.K;
}

/** The named dimension equal to d, or NULL. */
static const dim_name *dim_lookup(pp_dim d) {
  for (int i = 0; i < NDIMS; ++i)
    if (dim_eq(dim_names[i].dim, d)) return &dim_names[i];
  return NULL;
}

/* ---------------------------------------------------------------- dimension words */

/* Named dimensions have a customary SI spelling ("Pa*s"); others are spelled by exponents. */
const char *pp_units_si_symbol(pp_dim d, char *buf, size_t len) {
  const dim_name *n = dim_lookup(d);
  if (n) {
    snprintf(buf, len, "%s", n->si);
    return buf;
  }
  /* Unnamed: "kg^1 m^-1 s^-3" style, omitting zero exponents. */
  const char *sym[4] = {"kg", "m", "s", "K"};
  int e[4] = {d.kg, d.m, d.s, d.K};
  size_t used = 0;
  buf[0] = '\0';
  for (int i = 0; i < 4 && used < len; ++i) {
    if (e[i] == 0) continue;
    int w = e[i] == 1 ? snprintf(buf + used, len - used, "%s%s", used ? " " : "", sym[i])
                      : snprintf(buf + used, len - used, "%s%s^%d", used ? " " : "", sym[i], e[i]);
    if (w < 0) break;
    used += (size_t)w;
  }
  return buf;
}

const char *pp_units_dim_name(pp_dim d, char *buf, size_t len) {
  const dim_name *n = dim_lookup(d);
  return n ? n->name : pp_units_si_symbol(d, buf, len);
}

const char *pp_units_dim_phrase(pp_dim d, char *buf, size_t len) {
  const dim_name *n = dim_lookup(d);
  if (n) return n->phrase;
  char si[64];
  snprintf(buf, len, "a quantity in %s", pp_units_si_symbol(d, si, sizeof si));
  return buf;
}

const char *pp_units_example(pp_dim d) {
  const dim_name *n = dim_lookup(d);
  return n ? n->example : "1";
}

/* ---------------------------------------------------------------- parsing */

/** Length of the unit symbol at `p`: ASCII letters, the two UTF-8 micro signs, or "%". */
static size_t symbol_len(const char *p) {
  if (*p == '%') return 1;
  size_t n = 0;
  for (;;) {
    unsigned char c = (unsigned char)p[n];
    if (isalpha(c) && c < 0x80) {
      ++n;
    } else if ((c == 0xc2 && (unsigned char)p[n + 1] == 0xb5) ||
               (c == 0xce && (unsigned char)p[n + 1] == 0xbc)) {
      n += 2;
    } else {
      return n;
    }
  }
}

/** The unit spelled by the n bytes at sym (case-sensitive: "mm" is not "Mm"), or NULL. */
static const unit_def *unit_lookup(const char *sym, size_t n) {
  for (int i = 0; i < NUNITS; ++i)
    if (strlen(units[i].sym) == n && memcmp(units[i].sym, sym, n) == 0) return &units[i];
  return NULL;
}

/** Copy at most 40 bytes of `s` (n bytes) for quoting, with "..." when cut. */
static void quote(char *dst, size_t cap, const char *s, size_t n) {
  size_t k = n < 40 ? n : 40;
  while (k > 0 && k < n && ((unsigned char)s[k] & 0xc0) == 0x80) --k; /* UTF-8 boundary */
  snprintf(dst, cap, "%.*s%s", (int)k, s, k < n ? "..." : "");
  for (char *c = dst; *c; ++c)
    if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = '?';
}

/** The "write e.g." remedy for a wanted dimension. */
static void remedy(char *dst, size_t cap, pp_dim want) {
  char b[64];
  snprintf(dst, cap, "write %s such as '%s'", pp_units_dim_phrase(want, b, sizeof b),
           pp_units_example(want));
}

/* The unit terms of a value (u .. stop), each symbol^power, '/' inverting the next term:
 * their multiplier, divisor and exponent vector; *any when there is a term.  q quotes the
 * value and fix is the remedy for messages. */
static int parse_unit(const char *u, const char *stop, const char *q, const char *fix,
                      double *mul, double *div, int e[4], bool *any, char *why, size_t whylen) {
  bool percent = false;
  int sign = +1;
  while (u < stop) {
    /* one term: symbol, optional ^power */
    size_t n = symbol_len(u);
    if (n == 0 || u + n > stop) {
      snprintf(why, whylen, "unexpected '%c' in '%s'; %s", *u, q, fix);
      return PP_ERR_INPUT;
    }
    const unit_def *d = unit_lookup(u, n);
    if (!d) {
      char us[64];
      quote(us, sizeof us, u, n);
      snprintf(why, whylen, "unknown unit '%s' in '%s'; known units: %s", us, q, known_list);
      return PP_ERR_INPUT;
    }
    u += n;
    int power = 1;
    if (u < stop && *u == '^') {
      ++u;
      int s = +1;
      if (u < stop && (*u == '-' || *u == '+')) s = *u++ == '-' ? -1 : +1;
      if (u >= stop || !isdigit((unsigned char)*u)) {
        snprintf(why, whylen, "'^' in '%s' needs a whole power; write e.g. 'm^3'", q);
        return PP_ERR_INPUT;
      }
      power = 0;
      while (u < stop && isdigit((unsigned char)*u) && power < 100)
        power = 10 * power + (*u++ - '0');
      if (power > 9) {
        snprintf(why, whylen, "power in '%s' is too large; use powers up to 9", q);
        return PP_ERR_INPUT;
      }
      power *= s;
    } else if (u < stop && isdigit((unsigned char)*u)) {
      snprintf(why, whylen, "'%s' has a power without '^'; write e.g. 'kg/m^3'", q);
      return PP_ERR_INPUT;
    }
    /* "%" is a number, not a unit to combine: "50 %" only */
    if (d->sym[0] == '%') percent = true;
    if (percent && *any) {
      snprintf(why, whylen, "'%%' in '%s' must stand alone; write e.g. '50 %%'", q);
      return PP_ERR_INPUT;
    }
    *any = true;
    power *= sign;
    /* Prefixes below 1 divide by their exact inverse, so "2 mm" is the double nearest 0.002
     * (2 * 1e-3 would be 0.0020000000000000000416 and "300 mm" 0.30000000000000004). */
    if (d->factor >= 1.0) {
      if (power > 0)
        *mul *= pow(d->factor, power);
      else
        *div *= pow(d->factor, -power);
    } else {
      double inv = round(1.0 / d->factor);
      if (power > 0)
        *div *= pow(inv, power);
      else
        *mul *= pow(inv, -power);
    }
    /* exponents add up; they are checked for sanity after the loop */
    e[0] += power * d->dim.kg;
    e[1] += power * d->dim.m;
    e[2] += power * d->dim.s;
    e[3] += power * d->dim.K;
    /* separator: '*', '/', or blank (product); anything else is junk */
    while (u < stop && (*u == ' ' || *u == '\t')) ++u;
    sign = +1;
    if (u < stop && (*u == '*' || *u == '/')) {
      char op = *u++;
      sign = op == '/' ? -1 : +1;
      while (u < stop && (*u == ' ' || *u == '\t')) ++u;
      if (u >= stop) {
        snprintf(why, whylen, "unit in '%s' ends with '%c'; %s", q, op, fix);
        return PP_ERR_INPUT;
      }
    }
    if (percent && u < stop) {
      snprintf(why, whylen, "'%%' in '%s' must stand alone; write e.g. '50 %%'", q);
      return PP_ERR_INPUT;
    }
  }
  return 0;
}

/* Phases: trim; the number; the unit terms accumulating a multiplier, a divisor and the
 * exponent vector; the dimension check; the SI value (checked finite again: "1e308 km"). */
int pp_units_parse(const char *text, pp_dim want, double *si, char *why, size_t whylen) {
  char q[64], fix[96], b1[64], b2[64];
  char dummy[2];
  if (!why || whylen == 0) {
    why = dummy;
    whylen = sizeof dummy;
  }
  why[0] = '\0';
  if (!text || !si) {
    snprintf(why, whylen, "no value given; write a number");
    return PP_ERR_INPUT;
  }
  remedy(fix, sizeof fix, want);
  const char *p = text;
  while (*p == ' ' || *p == '\t') ++p;
  size_t tlen = strlen(p);
  while (tlen > 0 && (p[tlen - 1] == ' ' || p[tlen - 1] == '\t')) --tlen;
  quote(q, sizeof q, p, tlen);
  if (tlen == 0) {
    snprintf(why, whylen, "empty value; %s", fix);
    return PP_ERR_INPUT;
  }

  /* --- the number: strtod, then insist it was a plain finite decimal */
  char *end = NULL;
  double v = strtod(p, &end);
  if (end == p) {
    snprintf(why, whylen, "'%s' is not a number; %s", q, fix);
    return PP_ERR_INPUT;
  }
  for (const char *c = p; c < end; ++c) {
    if (!(isdigit((unsigned char)*c) || *c == '.' || *c == 'e' || *c == 'E' || *c == '+' ||
          *c == '-')) {
      snprintf(why, whylen, "'%s' is not a finite decimal number; %s", q, fix);
      return PP_ERR_INPUT;
    }
  }
  if (!isfinite(v)) {
    snprintf(why, whylen, "'%s' is not a finite number; %s", q, fix);
    return PP_ERR_INPUT;
  }

  /* --- the unit: a product of terms, each symbol^power, '/' inverting the next term */
  const char *u = end;
  const char *stop = p + tlen;
  while (u < stop && (*u == ' ' || *u == '\t')) ++u;
  double mul = 1.0, div = 1.0;
  int e[4] = {0, 0, 0, 0};
  bool any = false;
  if (parse_unit(u, stop, q, fix, &mul, &div, e, &any, why, whylen) != 0) return PP_ERR_INPUT;
  /* --- no unit: the number is SI, whatever the dimension */
  if (!any) {
    *si = v;
    return 0;
  }
  for (int i = 0; i < 4; ++i) {
    if (e[i] < -99 || e[i] > 99) {
      snprintf(why, whylen, "unit of '%s' has absurd powers; %s", q, fix);
      return PP_ERR_INPUT;
    }
  }
  /* --- the dimension must be exactly the wanted one */
  pp_dim got = {(signed char)e[0], (signed char)e[1], (signed char)e[2], (signed char)e[3]};
  if (!dim_eq(got, want)) {
    snprintf(why, whylen, "'%s' is %s but this key needs %s; write e.g. '%s'", q,
             pp_units_dim_phrase(got, b1, sizeof b1), pp_units_dim_phrase(want, b2, sizeof b2),
             pp_units_example(want));
    return PP_ERR_INPUT;
  }
  double r = v * mul / div;
  if (!isfinite(mul) || !isfinite(div)) r = INFINITY;
  if (!isfinite(r)) {
    snprintf(why, whylen, "'%s' is too large to represent; %s", q, fix);
    return PP_ERR_INPUT;
  }
  *si = r;
  return 0;
}
