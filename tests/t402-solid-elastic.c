/*
 * t402-solid-elastic — elastic bars against closed forms, solved by Newton on CHOLMOD.
 *
 * A bar 3W long, of width W (2D plane strain) or square section W × W (3D), is pulled by
 * prescribing the axial displacement of its end layers (thickness δ; the lateral components
 * free, one point holding the rigid motions).  In the middle third, away from the lateral
 * surfaces by δ, the axial and lateral strains are fitted; the reaction on the moving end
 * gives the mean stress σ = P / A (points whose family is complete, at least δ from the
 * lateral surfaces, enter the fit).  Closed form: uniaxial stress, ε_xx = σ / E, ε_yy = −ν ε_xx,
 * with E and ν of the lattice's effective stiffness, computed here from an interior point's
 * family: W(ε) = κ/2 (tr ε)² + α/(2m) Σ_j β V_j x_j² (n_j·ε_dev·n_j)² (MODEL.md: at fixed
 * horizon ratio the lattice family is anisotropic, and that does not shrink with Δ).
 *
 * The discrete bar departs from the closed form near its lateral surfaces (the skin of width
 * δ where families are cut; measured here it carries more than its share, so the interior
 * strain is lower), an error O(δ/W) = O(Δ) at fixed horizon ratio: measured 11.9, 6.0,
 * 3.0 % in 2D (W = 10, 20, 40 Δ) and 19.9, 14.2, 11.1 % in 3D (W = 8, 11, 14 Δ), order 1.0.  The test
 * runs three spacings and asserts that the errors in E fall monotonically at an observed order
 * between 0.5 and 2 and stay below 12 % (2D) / 20 % (3D) at the finest spacing; ν is checked
 * at the finest spacing to 0.05 absolute.
 * With the surface correction (`moments`, surface.h) every point has the bulk family's energy
 * for any homogeneous strain, and the skin error is gone: E is asserted within 1 % (2D) and
 * 3 % (3D) at every spacing (the targets at W = 10 Δ and 8 Δ) and at least 5 times
 * closer than uncorrected at the coarsest.  What is left comes from the edges, whose quarter
 * families cannot match the odd moments with positive weights (surface.h).  It prints the rate and the anisotropy of E_eff
 * against the isotropic E of the same K and μ.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "report_data.h"
#include "solid_problem.h"
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/newton.h"
#include "periporo/points.h"
#include "periporo/solid.h"
#include "periporo/surface.h"


typedef struct {
  double E_meas, nu_meas, E_eff, nu_eff;
} result;

static result bar(int dim, int nw, int corr) {
  result res = {0, 0, 0, 0};
  const double Wd = 0.02, h = Wd / nw, delta = 3.05 * h, L = 3 * Wd;
  pp_idx ns[3] = {3 * nw, nw, nw};
  pp_points *p = NULL;
  pp_cells *cl = NULL;
  pp_bonds *b = NULL;
  ctx c;
  memset(&c, 0, sizeof c);
  pp_newton *nwt = NULL;
  CHECK(pp_points_block(dim, ns, h, &p) == 0, "block");
  CHECK(pp_cells_renumber(p, delta, &cl) == 0, "cells");
  CHECK(pp_bonds_build(p, cl, delta, PP_PARTIAL_NONE, NULL, 0, &b) == 0, "bonds");
  CHECK(pp_solid_create(p, b, 2.2e6, 1.67e6, 0, &c.s) == 0, "solid");
  if (!c.s) goto done;
  c.p = p;
  if (corr) {
    double *w = malloc((size_t)b->nbonds * sizeof *w);
    pp_surface_stats st;
    CHECK(pp_surface_weights(p, b, w, &st) == 0, "weights");
    CHECK(pp_solid_set_weights(c.s, w) == 0, "set weights");
    printf("  surface correction: %lld points corrected, worst moment mismatch %.2e, weights in "
           "[%.2e, %.3g]\n", (long long)st.corrected, st.worst, st.cmin, st.cmax);
    free(w);
  }
  pp_solid_set_q(c.s, NULL);
  CHECK(pp_solid_pattern(c.s, &c.pat) == 0, "pattern");
  const size_t nd = (size_t)p->n * dim;
  uint8_t *presc = calloc(nd, 1);
  double *u = calloc(nd, sizeof *u);
  const double U = 1e-5; /* m: a mean strain of 1.7e-4 */
  pp_idx anchor = -1;
  double best = 1e9;
  for (pp_idx i = 0; i < p->n; ++i) {
    double x = p->x[0][i];
    if (x < delta) {
      presc[(size_t)i * dim] = 1;
      double dist = fabs(p->x[1][i] - Wd / 2) + (dim == 3 ? fabs(p->x[2][i] - Wd / 2) : 0);
      if (dist < best) best = dist, anchor = i;
    } else if (x > L - delta) {
      presc[(size_t)i * dim] = 1;
      u[(size_t)i * dim] = U;
    }
  }
  for (int a = 1; a < dim; ++a) presc[(size_t)anchor * dim + a] = 1;
  if (dim == 3) { /* the rotation about x: hold z of a second end point beside the anchor */
    for (pp_idx i = 0; i < p->n; ++i)
      if (p->x[0][i] < delta && fabs(p->x[2][i] - p->x[2][anchor]) < 1e-9 &&
          fabs(p->x[1][i] - p->x[1][anchor] - h) < 1e-9)
        presc[(size_t)i * dim + 2] = 1;
  }
  pp_newton_problem prob = {&c, dim, p->n, &c.pat, residual, prepare, trow};
  pp_newton_opts o = {1e-10, 0, 10, 0, 40, 0, 0, 0};
  CHECK(pp_newton_create(&prob, presc, &o, &nwt) == 0, "newton");
  if (!nwt) goto done2;
  int rc = pp_newton_solve(nwt, u, 1e-9);
  CHECK(rc == 0, "newton failed: %s", pp_error_message());
  /* reaction on the moving end, interior strain fit */
  const double *F = pp_newton_last_residual(nwt);
  double P = 0;
  for (pp_idx i = 0; i < p->n; ++i)
    if (p->x[0][i] > L - delta) P -= F[(size_t)i * dim];
  double A = dim == 2 ? Wd : Wd * Wd;
  double sxx = 0, sx = 0, sux = 0, sxux = 0, syy = 0, sy = 0, suy = 0, syuy = 0, cnt = 0;
  pp_idx centre = -1;
  double cbest = 1e9;
  for (pp_idx i = 0; i < p->n; ++i) {
    double x = p->x[0][i];
    int in = x > L / 3 && x < 2 * L / 3;
    for (int d = 1; d < dim; ++d) in &= p->x[d][i] > delta && p->x[d][i] < Wd - delta;
    if (!in) continue;
    double y = p->x[1][i], ux = u[(size_t)i * dim], uy = u[(size_t)i * dim + 1];
    sx += x, sxx += x * x, sux += ux, sxux += x * ux;
    sy += y, syy += y * y, suy += uy, syuy += y * uy;
    cnt += 1;
    double dc = fabs(x - L / 2) + fabs(y - Wd / 2) + (dim == 3 ? fabs(p->x[2][i] - Wd / 2) : 0);
    if (dc < cbest) cbest = dc, centre = i;
  }
  CHECK(cnt > 10, "too few interior points (%g)", cnt);
  double exx = (cnt * sxux - sx * sux) / (cnt * sxx - sx * sx);
  double eyy = (cnt * syuy - sy * suy) / (cnt * syy - sy * sy);
  res.E_meas = P / A / exx;
  res.nu_meas = -eyy / exx;
  pp_solid_uniaxial_moduli(c.s, centre, &res.E_eff, &res.nu_eff);
  pp_newton_destroy(&nwt);
done2:
  free(presc);
  free(u);
done:
  pp_csr_free(&c.pat);
  pp_solid_destroy(&c.s);
  pp_bonds_destroy(&b);
  pp_cells_destroy(&cl);
  pp_points_destroy(&p);
  return res;
}

static FILE *report; /* tests/report's data (report_data.h), or NULL */

static void convergence(int dim, const int *nws, double tol_finest, int corr, double *err) {
  result r[3];
  for (int k = 0; k < 3; ++k) {
    r[k] = bar(dim, nws[k], corr);
    err[k] = fabs(r[k].E_meas - r[k].E_eff) / r[k].E_eff;
    if (report) fprintf(report, "%dD %s,%d,%.6g\n", dim, corr ? "moments" : "none", nws[k], 100 * err[k]);
    printf("%dD bar%s, W = %2d spacings: E = %.5g Pa (effective %.5g, error %.2f %%), nu = %.4f "
           "(effective %.4f)\n",
           dim, corr ? " (corrected)" : "", nws[k], r[k].E_meas, r[k].E_eff, 100 * err[k], r[k].nu_meas, r[k].nu_eff);
  }
  double order = log(err[1] / err[2]) / log((double)nws[2] / nws[1]);
  const double K = 2.2e6, mu = 1.67e6;
  double Eiso = dim == 3 ? 9 * K * mu / (3 * K + mu)
                         : 4 * mu * (K + mu / 3) / (K + mu / 3 + mu); /* plane strain: 4μ(λ+μ)/(λ+2μ) */
  printf("%dD: observed order %.2f; lattice anisotropy E_eff / E_isotropic = %.4f\n", dim, order,
         r[2].E_eff / Eiso);
  CHECK(fabs(r[2].nu_meas - r[2].nu_eff) < 0.05, "nu %g vs %g", r[2].nu_meas, r[2].nu_eff);
  if (corr) { /* every spacing within the bound */
    for (int k = 0; k < 3; ++k) CHECK(err[k] < tol_finest, "W = %d: error %g", nws[k], err[k]);
    return;
  }
  CHECK(err[0] > err[1] && err[1] > err[2], "errors do not fall: %g %g %g", err[0], err[1], err[2]);
  CHECK(order > 0.5 && order < 2.0, "observed order %g", order);
  CHECK(err[2] < tol_finest, "finest error %g", err[2]);
}

int main(void) {
  const int n2[3] = {10, 20, 40}, n3[3] = {8, 11, 14};
  double e2[3], e3[3], c2[3], c3[3];
  report = report_open("elastic_bar");
  convergence(2, n2, 0.12, 0, e2);
  convergence(3, n3, 0.20, 0, e3);
  /* the surface correction (surface.h): bounds 1 % in 2D at W = 10 Δ and 3 % in 3D at
   * W = 8 Δ (what the correction set out to reach); measured 0.63 and 0.71 %, and 0.14 % (2D,
   * W = 40 Δ) and 0.44 % (3D, W = 14 Δ) at the finest */
  convergence(2, n2, 0.01, 1, c2);
  convergence(3, n3, 0.03, 1, c3);
  CHECK(c2[0] < 0.2 * e2[0] && c3[0] < 0.2 * e3[0], "the correction gains less than 5x: 2D %g vs %g, "
        "3D %g vs %g", c2[0], e2[0], c3[0], e3[0]);
  if (report) { /* the asserted bounds */
    fprintf(report, "3D bound none (finest),%d,20\n3D bound none (finest),%d,20\n", n3[0], n3[2]);
    fprintf(report, "3D bound moments,%d,3\n3D bound moments,%d,3\n", n3[0], n3[2]);
    fprintf(report, "2D bound moments,%d,1\n2D bound moments,%d,1\n", n2[0], n2[2]);
    fclose(report);
  }
  return check_status("t402-solid-elastic");
}
