/*
 * t406-solid-biaxial — elastic plates in biaxial strain against closed forms, solved by Newton
 * on CHOLMOD (the biaxial companion of t402's bar in uniaxial stress).
 *
 * A square plate W × W (2D plane strain) or W × W × T, T = W/2 (3D) is strained through its
 * four side layers of thickness δ, which act as rollers: the normal component is prescribed
 * to the far field, u_x = ε_xx (x − W/2) in x < δ and x > W − δ, u_y = ε_yy (y − W/2) in
 * y < δ and y > W − δ (corners: both), the tangential one is free.  3D: the faces z = 0, T
 * are free, so the plate is in biaxial strain with σ_zz = 0 and ε_zz follows from the
 * lattice's Poisson coupling; one centre point holds u_z against the z translation (the
 * rollers hold the rotations) and its reaction is checked to vanish.  Two loads: equal
 * biaxial ε_xx = ε_yy = ε and unequal biaxial ε_xx = ε, ε_yy = −ε/2.
 *
 * Closed form: the homogeneous strain ε (3D: ε_zz = −(C_zx ε_xx + C_zy ε_yy) / C_zz), i.e.
 * u = ε·x, and the stress σ = C_eff : ε.  C_eff is the lattice's effective stiffness (MODEL.md:
 * at fixed horizon ratio the lattice family is anisotropic, and that does not shrink with Δ),
 * evaluated here on its own from the interior centre point's family as the stress of
 * W(ε) = κ/2 (tr ε)² + α/(2m) Σ_j β V_j x² (n·ε_dev·n)², κ and α from K and μ, and
 * cross-checked against pp_solid_uniaxial_moduli's E (1e-10).  A printed line gives its
 * anisotropy against the isotropic C of the same K and μ (C_xx = λ + 2μ, C_xy = λ).
 *
 * Compared, on the interior points (complete family, at least δ from the loaded layers:
 * 2δ < x, y < W − 2δ; 3D also δ < z < T − δ):
 *  - displacement: the strains fitted by least squares to u_x(x), u_y(y) (, u_z(z)) against
 *    the closed form, e_u = max_a |ε_fit,aa − ε_aa| / ε; 3D also the fitted ε_zz against the
 *    Poisson coupling of the fitted in-plane strains, −(C_zx ε_xx + C_zy ε_yy) / C_zz (this
 *    sees C_zx / C_zz alone, whatever the boundary does to the in-plane strains); and the
 *    interior field is linear: its largest deviation from the fitted linear field stays below
 *    1 % of ε W (measured ≤ 0.2 %, in u_z at the interior's corners, where the through-thickness
 *    strain still feels the loaded layers; at a fixed 2δ from them this does not vanish with Δ,
 *    so it is a bound, not a convergence check);
 *  - stress: the reaction on the layer x > W − δ (y > W − δ) per unit side length W (2D) or
 *    side area W T (3D) against σ_xx (σ_yy) of C_eff : ε,
 *    e_σ = max_a |σ_aa − σ_eff,aa| / max_a |σ_eff,aa|.
 *
 * Why they differ: the skin of width δ where families are cut — the outer part of the loaded
 * layers and, in 3D, the free faces — responds with another stiffness than the bulk.  Free
 * points next to the loaded layers bond to skin points, so the interior strain is not quite
 * the prescribed one (measured: above it); the bonds crossing a loaded side near its edges
 * join skin points, so the reaction per unit side is not σ (measured: above it).  Both are
 * O(δ/W) at fixed horizon ratio δ = 3.05 Δ; measured (equal / unequal biaxial):
 *   2D, W = 16, 32, 64 Δ:          e_σ  9.5, 4.3, 2.05 % / 14.2, 6.5, 3.1 %, order 1.05
 *                                  e_u  4.4, 1.8, 0.83 % /  4.1, 1.7, 0.80 %, order 1.1
 *   3D, W = 16, 20, 24 Δ, T = W/2: e_σ 15.5, 12.1, 9.9 %  / 19.6, 15.2, 12.5 %, order 1.1
 *                                  e_u  3.5, 2.7, 2.2 %   /  3.1, 2.4, 1.9 %,  order 1.2
 *                                  ε_zz coupling at the finest 0.87 / 0.22 % of ε.
 * In 3D the skin takes half of the thickness even at the finest spacing (δ/T = 0.25), so the
 * raw stress error is large; its leading O(Δ) term is removed by Richardson extrapolation of
 * the two finest reactions at order 1, σ_R = σ₃ + (σ₃ − σ₂) / (W₃/W₂ − 1): measured 0.17 /
 * 0.24 % (2D) and 0.85 / 1.25 % (3D) from C_eff : ε.  Note that in 3D the raw finest stress
 * of the equal biaxial load lands within 0.1 % of the *isotropic* closed form only because
 * the skin's +10 % offsets the lattice's −9 %; the extrapolation tells them apart.  (2D equal
 * biaxial strain is purely volumetric, so there C_eff : ε = C_iso : ε exactly: the lattice
 * anisotropy is deviatoric; the unequal load sees it.)
 *
 * Asserted per dimension and load: e_σ and e_u fall monotonically at an observed order (two
 * finest spacings) between 0.5 and 2; at the finest spacing e_σ < 4 % (2D) / 15 % (3D),
 * e_u < 1.5 % (2D) / 3 % (3D), the 3D ε_zz coupling within 2 % of ε, and the extrapolated
 * stress within 1 % (2D) / 3 % (3D) of C_eff : ε.  Each tolerance is about 1.2–4 × the
 * measured error.  Checked by hand: scaling the expected C_eff by 1.1 or 0.9, or only κ, or
 * only α, by ±10 %, fails the extrapolated-stress check (and others) in every case.
 *
 * With the surface correction (`moments`, surface.h) every plate runs again.  The stress
 * error falls at every spacing (asserted: below the uncorrected one; measured at the finest
 * 1.42 / 2.00 % in 2D, 2.83 / 3.99 % in 3D), but the interior strain error rises (1.77 /
 * 1.75 % in 2D, 4.06 / 3.56 % in 3D at the finest; the interior strain comes out above the
 * prescribed one, and more so: the free points next to the loaded layers have full families
 * but partners in the layers' skin, whose weights now differ from 1; not pursued further).
 * The correction gives each point the bulk energy; it does not make a homogeneous strain an
 * equilibrium within 2δ of a surface.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "solid_problem.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/newton.h"
#include "periporo/points.h"
#include "periporo/solid.h"
#include "periporo/surface.h"

static const double K_BULK = 2.2e6, MU = 1.67e6; /* Pa, as t402 */
static const double EPS = 1e-4;                  /* strain magnitude of the loads */
enum { NCASE = 2 };
/* far-field in-plane strains (ε_xx, ε_yy): equal biaxial, unequal biaxial */
static const double LOADS[NCASE][2] = {{1e-4, 1e-4}, {1e-4, -0.5e-4}};
static const char *const LOAD_NAME[NCASE] = {"equal biaxial  ", "unequal biaxial"};


/*
 * The normal block C[a][b] = ∂σ_aa/∂ε_bb of the effective stiffness seen from point i's
 * family, from the stress of W(ε) (independent of pp_solid's own evaluation):
 *   m = Σ_j β V_j x²,   σ = ∂W/∂ε = κ (tr ε) I + (α/m) Σ_j β V_j x² (n·ε_dev·n) (n⊗n − I/d).
 * Shears decouple from normal strains on the cubic lattice, so the normal block is enough.
 */
static void effective_stiffness(const pp_solid *s, pp_idx i, double C[3][3], double *m_out) {
  const pp_points *p = s->p;
  const pp_bonds *b = s->b;
  const int d = p->dim;
  const double kappa = d == 3 ? K_BULK : K_BULK + MU / 3, alpha = d == 3 ? 15 * MU : 8 * MU;
  double m = 0;
  for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
    pp_idx j = b->j[k];
    double x2 = 0;
    for (int a = 0; a < d; ++a) x2 += (p->x[a][j] - p->x[a][i]) * (p->x[a][j] - p->x[a][i]);
    m += pp_bond_vfrac(b, k) * p->vol[j] * x2;
  }
  *m_out = m;
  for (int c = 0; c < d; ++c) { /* unit strain ε = e_c ⊗ e_c: tr ε = 1 */
    double dev[3] = {0, 0, 0}, sig[3] = {0, 0, 0};
    for (int a = 0; a < d; ++a) dev[a] = (a == c ? 1.0 : 0.0) - 1.0 / d, sig[a] = kappa;
    for (int64_t k = b->ptr[i]; k < b->ptr[i + 1]; ++k) {
      pp_idx j = b->j[k];
      double n[3] = {0, 0, 0}, x2 = 0, q = 0;
      for (int a = 0; a < d; ++a) n[a] = p->x[a][j] - p->x[a][i], x2 += n[a] * n[a];
      for (int a = 0; a < d; ++a) n[a] /= sqrt(x2), q += dev[a] * n[a] * n[a];
      double w = alpha / m * pp_bond_vfrac(b, k) * p->vol[j] * x2 * q;
      for (int a = 0; a < d; ++a) sig[a] += w * (n[a] * n[a] - 1.0 / d);
    }
    for (int a = 0; a < d; ++a) C[a][c] = sig[a];
  }
}

/* The closed form of a load: strains (3D: σ_zz = 0 gives ε_zz) and in-plane stresses. */
static void closed_form(int d, double C[3][3], const double load[2], double eps[3],
                        double sig[2]) {
  eps[0] = load[0], eps[1] = load[1], eps[2] = 0;
  if (d == 3) eps[2] = -(C[2][0] * eps[0] + C[2][1] * eps[1]) / C[2][2];
  for (int a = 0; a < 2; ++a) {
    sig[a] = 0;
    for (int c = 0; c < d; ++c) sig[a] += C[a][c] * eps[c];
  }
}

typedef struct {
  double sig_meas[2], sig_eff[2], sig_iso[2]; /* σ_xx, σ_yy, Pa */
  double eps_meas[3], eps_eff[3];             /* interior strains (ε_zz: 3D only) */
  double ezz_coupled;                         /* −(C_zx ε_xx,fit + C_zy ε_yy,fit) / C_zz */
  double dev_max;                             /* max |u − fitted linear field| / (ε W) */
  double anchor_F;                            /* |F_z| at the z anchor / the reaction P_x */
} caseres;

typedef struct {
  caseres c[NCASE];
  double Ceff[3][3], Ciso[3][3];
  double E_lib, E_mine, m_lib, m_mine, kappa_lib, alpha_lib;
  int ninterior;
} result;

/* Least-squares slope of u_a against x_a over the interior points. */
static double slope(const pp_points *p, const double *u, const uint8_t *in, int a) {
  double sx = 0, sxx = 0, su = 0, sxu = 0, c = 0;
  for (pp_idx i = 0; i < p->n; ++i) {
    if (!in[i]) continue;
    double x = p->x[a][i], v = u[(size_t)i * p->dim + a];
    sx += x, sxx += x * x, su += v, sxu += x * v, c += 1;
  }
  return (c * sxu - sx * su) / (c * sxx - sx * sx);
}

static int corrected; /* the plates with the surface correction's weights (surface.h) */
static double es_none[2][NCASE][3], eu_none[2][NCASE][3]; /* the uncorrected errors, by dim */

static result plate(int dim, int nw) {
  result res;
  memset(&res, 0, sizeof res);
  const int nt = nw / 2;
  const double Wd = 0.02, h = Wd / nw, delta = 3.05 * h, T = nt * h;
  const double ctr[3] = {Wd / 2, Wd / 2, T / 2};
  pp_idx ns[3] = {nw, nw, nt};
  pp_points *p = NULL;
  pp_cells *cl = NULL;
  pp_bonds *b = NULL;
  ctx c;
  memset(&c, 0, sizeof c);
  pp_newton *nwt = NULL;
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, delta, &cl) == 0, "cells");
  CHECK(pp_bonds_build(p, cl, delta, PP_PARTIAL_NONE, NULL, 0, &b) == 0, "bonds");
  CHECK(pp_solid_create(p, b, K_BULK, MU, 0, &c.s) == 0, "solid");
  if (!c.s) goto done;
  c.p = p;
  if (corrected) {
    double *w = malloc((size_t)b->nbonds * sizeof *w);
    CHECK(w && pp_surface_weights(p, b, w, NULL) == 0 && pp_solid_set_weights(c.s, w) == 0,
          "surface weights");
    free(w);
  }
  pp_solid_set_q(c.s, NULL);
  CHECK(pp_solid_pattern(c.s, &c.pat) == 0, "pattern");
  const size_t nd = (size_t)p->n * dim;
  uint8_t *presc = calloc(nd, 1), *in = calloc((size_t)p->n, 1);
  double *u = calloc(nd, sizeof *u);
  pp_idx centre = -1;
  double best = 1e9;
  for (pp_idx i = 0; i < p->n; ++i) {
    int inside = 1;
    for (int a = 0; a < 2; ++a) {
      double x = p->x[a][i];
      if (x < delta || x > Wd - delta) presc[(size_t)i * dim + a] = 1; /* rollers */
      inside &= x > 2 * delta && x < Wd - 2 * delta;
    }
    if (dim == 3) inside &= p->x[2][i] > delta && p->x[2][i] < T - delta;
    in[i] = (uint8_t)inside;
    res.ninterior += inside;
    double dc = 0;
    for (int a = 0; a < dim; ++a) dc += fabs(p->x[a][i] - ctr[a]);
    if (dc < best) best = dc, centre = i;
  }
  const pp_idx anchor = centre; /* 3D: holds u_z only (the z translation) */
  if (dim == 3) presc[(size_t)anchor * dim + 2] = 1;
  CHECK(res.ninterior > 10, "too few interior points (%d)", res.ninterior);

  /* the effective stiffness, evaluated here, and what the library says of the same family */
  effective_stiffness(c.s, centre, res.Ceff, &res.m_mine);
  res.m_lib = c.s->m[centre];
  res.kappa_lib = c.s->kappa, res.alpha_lib = c.s->alpha;
  double nu;
  pp_solid_uniaxial_moduli(c.s, centre, &res.E_lib, &nu);
  {
    double (*C)[3] = res.Ceff; /* uniaxial stress along x: E = 1 / S_xx = det C / cofactor */
    if (dim == 2) {
      res.E_mine = (C[0][0] * C[1][1] - C[0][1] * C[1][0]) / C[1][1];
    } else {
      double det = C[0][0] * (C[1][1] * C[2][2] - C[1][2] * C[2][1]) -
                   C[0][1] * (C[1][0] * C[2][2] - C[1][2] * C[2][0]) +
                   C[0][2] * (C[1][0] * C[2][1] - C[1][1] * C[2][0]);
      res.E_mine = det / (C[1][1] * C[2][2] - C[1][2] * C[2][1]);
    }
    const double lam = K_BULK - 2 * MU / 3;
    for (int a = 0; a < dim; ++a)
      for (int e = 0; e < dim; ++e) res.Ciso[a][e] = a == e ? lam + 2 * MU : lam;
  }

  pp_newton_problem prob = {&c, dim, p->n, &c.pat, residual, prepare, trow};
  pp_newton_opts o = {1e-10, 0, 10, 0, 40, 0, 0, 0};
  CHECK(pp_newton_create(&prob, presc, &o, &nwt) == 0, "newton");
  if (!nwt) goto done2;
  for (int k = 0; k < NCASE; ++k) { /* same matrix for both loads: one factorisation */
    caseres *r = &res.c[k];
    double eiso[3];
    closed_form(dim, res.Ceff, LOADS[k], r->eps_eff, r->sig_eff);
    closed_form(dim, res.Ciso, LOADS[k], eiso, r->sig_iso);
    for (pp_idx i = 0; i < p->n; ++i)
      for (int a = 0; a < dim; ++a) {
        size_t q = (size_t)i * dim + a;
        u[q] = a < 2 && presc[q] ? LOADS[k][a] * (p->x[a][i] - ctr[a]) : 0;
      }
    int rc = pp_newton_solve(nwt, u, 1e-9);
    CHECK(rc == 0, "newton failed: %s", pp_error_message());
    /* reactions on the layers x > W − δ and y > W − δ, per unit side length / area */
    const double *F = pp_newton_last_residual(nwt);
    const double A = dim == 2 ? Wd : Wd * T;
    double P[2] = {0, 0};
    for (int a = 0; a < 2; ++a) {
      for (pp_idx i = 0; i < p->n; ++i)
        if (p->x[a][i] > Wd - delta) P[a] -= F[(size_t)i * dim + a];
      r->sig_meas[a] = P[a] / A;
    }
    if (dim == 3) r->anchor_F = fabs(F[(size_t)anchor * dim + 2]) / fabs(P[0]);
    /* interior strains, and the deviation of the field from the fitted linear one */
    for (int a = 0; a < dim; ++a) r->eps_meas[a] = slope(p, u, in, a);
    if (dim == 3)
      r->ezz_coupled =
          -(res.Ceff[2][0] * r->eps_meas[0] + res.Ceff[2][1] * r->eps_meas[1]) / res.Ceff[2][2];
    double off[3] = {0, 0, 0};
    for (pp_idx i = 0; i < p->n; ++i)
      if (in[i])
        for (int a = 0; a < dim; ++a)
          off[a] += u[(size_t)i * dim + a] - r->eps_meas[a] * (p->x[a][i] - ctr[a]);
    for (int a = 0; a < dim; ++a) off[a] /= res.ninterior;
    double dev = 0;
    for (pp_idx i = 0; i < p->n; ++i)
      if (in[i])
        for (int a = 0; a < dim; ++a)
          dev = fmax(dev, fabs(u[(size_t)i * dim + a] - off[a] -
                               r->eps_meas[a] * (p->x[a][i] - ctr[a])));
    r->dev_max = dev / (EPS * Wd);
  }
  pp_newton_destroy(&nwt);
done2:
  free(presc);
  free(in);
  free(u);
done:
  pp_csr_free(&c.pat);
  pp_solid_destroy(&c.s);
  pp_bonds_destroy(&b);
  pp_cells_destroy(&cl);
  pp_points_destroy(&p);
  return res;
}

/* max_a |σ_a − σ_eff,a| / max_a |σ_eff,a| over a = xx, yy */
static double stress_scale(const caseres *c) { return fmax(fabs(c->sig_eff[0]), fabs(c->sig_eff[1])); }
static double stress_error(const caseres *c) {
  double nrm = stress_scale(c);
  return fmax(fabs(c->sig_meas[0] - c->sig_eff[0]), fabs(c->sig_meas[1] - c->sig_eff[1])) / nrm;
}
static double strain_error(int dim, const caseres *c) {
  double e = 0;
  for (int a = 0; a < dim; ++a) e = fmax(e, fabs(c->eps_meas[a] - c->eps_eff[a]));
  return e / EPS;
}

typedef struct {
  double sig, eps, richardson; /* finest e_σ, finest e_u, extrapolated stress */
} tolerances;

static void convergence(int dim, const int nws[3], tolerances tol) {
  result r[3];
  for (int l = 0; l < 3; ++l) {
    r[l] = plate(dim, nws[l]);
    /* the independent C_eff against the library's view of the same family */
    CHECK(fabs(r[l].m_mine - r[l].m_lib) <= 1e-12 * r[l].m_lib, "m %g vs %g", r[l].m_mine,
          r[l].m_lib);
    CHECK(fabs(r[l].kappa_lib - (dim == 3 ? K_BULK : K_BULK + MU / 3)) <= 1e-9 * K_BULK &&
              fabs(r[l].alpha_lib - (dim == 3 ? 15 : 8) * MU) <= 1e-9 * MU,
          "kappa %g alpha %g", r[l].kappa_lib, r[l].alpha_lib);
    CHECK(fabs(r[l].E_mine - r[l].E_lib) <= 1e-10 * r[l].E_lib, "E %.12g vs library %.12g",
          r[l].E_mine, r[l].E_lib);
  }
  double (*Ce)[3] = r[2].Ceff, (*Ci)[3] = r[2].Ciso;
  if (dim == 2)
    printf("2D: lattice anisotropy C_eff / C_isotropic: xx %.4f, xy %.4f (%d interior points "
           "at the finest)\n",
           Ce[0][0] / Ci[0][0], Ce[0][1] / Ci[0][1], r[2].ninterior);
  else
    printf("3D: lattice anisotropy C_eff / C_isotropic: xx %.4f, xy %.4f, zz %.4f, xz %.4f (%d "
           "interior points at the finest)\n",
           Ce[0][0] / Ci[0][0], Ce[0][1] / Ci[0][1], Ce[2][2] / Ci[2][2], Ce[0][2] / Ci[0][2],
           r[2].ninterior);
  for (int k = 0; k < NCASE; ++k) {
    double es[3], eu[3];
    for (int l = 0; l < 3; ++l) {
      const caseres *c = &r[l].c[k];
      es[l] = stress_error(c), eu[l] = strain_error(dim, c);
      printf("%dD%s %s W = %2d: sigma_xx %8.3f  sigma_yy %8.3f Pa (C_eff:eps %8.3f %8.3f), "
             "e_sigma %5.2f %%; eps %.4e %.4e",
             dim, corrected ? " corrected" : "", LOAD_NAME[k], nws[l], c->sig_meas[0], c->sig_meas[1], c->sig_eff[0],
             c->sig_eff[1], 100 * es[l], c->eps_meas[0], c->eps_meas[1]);
      if (dim == 3) printf(" %.4e (closed %.4e)", c->eps_meas[2], c->eps_eff[2]);
      printf(", e_u %5.2f %%, nonlinearity %.1e\n", 100 * eu[l], c->dev_max);
    }
    const double ratio = (double)nws[2] / nws[1];
    double os = log(es[1] / es[2]) / log(ratio), ou = log(eu[1] / eu[2]) / log(ratio);
    const caseres *c2 = &r[1].c[k], *c3 = &r[2].c[k];
    double nrm = stress_scale(c3), eR = 0, sR[2];
    for (int a = 0; a < 2; ++a) {
      sR[a] = c3->sig_meas[a] + (c3->sig_meas[a] - c2->sig_meas[a]) / (ratio - 1);
      eR = fmax(eR, fabs(sR[a] - c3->sig_eff[a]) / nrm);
    }
    printf("%dD%s %s: observed order e_sigma %.2f, e_u %.2f; extrapolated sigma %.3f %.3f Pa "
           "(error %.2f %%); C_eff:eps / C_iso:eps = %.4f %.4f\n",
           dim, corrected ? " corrected" : "", LOAD_NAME[k], os, ou, sR[0], sR[1], 100 * eR, c3->sig_eff[0] / c3->sig_iso[0],
           c3->sig_eff[1] / c3->sig_iso[1]);
    if (corrected) { /* every plate's stress closer to C_eff : ε than without the correction;
                        the interior strain is not (printed, see the header) */
      for (int l = 0; l < 3; ++l) {
        CHECK(es[l] < es_none[dim - 2][k][l], "W = %d: stress error %g, uncorrected %g", nws[l],
              es[l], es_none[dim - 2][k][l]);
        CHECK(r[l].c[k].dev_max < 0.01, "interior field not linear: %g", r[l].c[k].dev_max);
      }
      printf("%dD %s, the surface correction: e_sigma %.2f %% (uncorrected %.2f %%), e_u %.2f %% "
             "(uncorrected %.2f %%) at W = %d\n", dim, LOAD_NAME[k], 100 * es[2],
             100 * es_none[dim - 2][k][2], 100 * eu[2], 100 * eu_none[dim - 2][k][2], nws[2]);
      continue;
    }
    for (int l = 0; l < 3; ++l) es_none[dim - 2][k][l] = es[l], eu_none[dim - 2][k][l] = eu[l];
    CHECK(es[0] > es[1] && es[1] > es[2], "stress errors do not fall: %g %g %g", es[0], es[1],
          es[2]);
    CHECK(eu[0] > eu[1] && eu[1] > eu[2], "strain errors do not fall: %g %g %g", eu[0], eu[1],
          eu[2]);
    CHECK(os > 0.5 && os < 2.0, "stress: observed order %g", os);
    CHECK(ou > 0.5 && ou < 2.0, "strain: observed order %g", ou);
    CHECK(es[2] < tol.sig, "finest stress error %g (tolerance %g)", es[2], tol.sig);
    CHECK(eu[2] < tol.eps, "finest strain error %g (tolerance %g)", eu[2], tol.eps);
    CHECK(eR < tol.richardson, "extrapolated stress error %g (tolerance %g)", eR, tol.richardson);
    for (int l = 0; l < 3; ++l)
      CHECK(r[l].c[k].dev_max < 0.01, "interior field not linear: %g", r[l].c[k].dev_max);
    if (dim == 3) {
      double ez = fabs(c3->eps_meas[2] - c3->ezz_coupled) / EPS;
      printf("3D %s: eps_zz %.4e against the coupling of the fitted in-plane strains %.4e "
             "(%.2f %% of eps); anchor reaction / P = %.1e\n",
             LOAD_NAME[k], c3->eps_meas[2], c3->ezz_coupled, 100 * ez, c3->anchor_F);
      CHECK(ez < 0.02, "eps_zz coupling %g", ez);
      for (int l = 0; l < 3; ++l)
        CHECK(r[l].c[k].anchor_F < 1e-6, "anchor carries %g of the reaction", r[l].c[k].anchor_F);
    }
  }
}

int main(void) {
  const int n2[3] = {16, 32, 64}, n3[3] = {16, 20, 24}; /* W / Δ; 3D T = W / 2 */
  convergence(2, n2, (tolerances){0.04, 0.015, 0.01});
  convergence(3, n3, (tolerances){0.15, 0.03, 0.03});
  corrected = 1; /* tolerances unused: each error against its uncorrected twin */
  convergence(2, n2, (tolerances){0, 0, 0});
  convergence(3, n3, (tolerances){0, 0, 0});
  return check_status("t406-solid-biaxial");
}
