// bench/bench_updown.cc — the rank-k update lever measured: after bonds break, update the
// Cholesky factor of the LPS tangent (CHOLMOD's Modify module) instead of refactorising.
// Registered here, run by bench_main.cc's main().
//
// Matrix: the mechanics tangent of the wing specimen's exact lattice (141 x 141 points,
// Δ = 1 mm, horizon 3.05Δ, K = 700 MPa, μ = 150 MPa: 39,762 unknowns less the bottom three
// rows of points, held fixed so that the matrix is SPD), ordered and factorised by CHOLMOD
// (supernodal).  Then `pairs` bond pairs break one after another along a vertical line at
// the centre, as at a crack front: each point of the line is pulled 1 µm along x, which
// breaks its bond to its left neighbour only.  For each pair the change of the tangent, ΔK,
// is taken from the tangent rows of the points around it before and after the break, and
// split into rank-one terms by its eigenvectors; all the updates go first, then the
// downdates (the factor stays that of an SPD matrix throughout).
// Case cholmod/updown_vs_refactor/<pairs>, one iteration, manual time = the update path:
//   convert_s      supernodal LL' → simplicial LDL' (cholmod_updown works on the latter)
//   updown_s       the cholmod_updown calls (up to 8 columns a call)
//   refactorise_s  cholmod_factorize of the broken matrix, supernodal, for comparison
//   rank           columns of the update (2 per pair were measured)
//   solve_simplicial_s / solve_supernodal_s   one solve with each factor
//   rel_diff       ‖x_update − x_refactorised‖ / ‖x_refactorised‖ for one right-hand side
//   fill_added     nonzeros the updates added to the simplicial factor
// The part left out of the timing is the ΔK and its eigenvectors (dense, ≤ 62 unknowns a
// pair here); an implementation would write ΔK's two vectors down directly.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

extern "C" {
#include <suitesparse/cholmod.h>

#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/csr.h"
#include "periporo/error.h"
#include "periporo/points.h"
#include "periporo/solid.h"

void dsyev_(const char *jobz, const char *uplo, const int *n, double *a, const int *lda,
            double *w, double *work, const int *lwork, int *info);
}

namespace {

double wall() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct lattice {
  pp_points *p = nullptr;
  pp_cells *c = nullptr;
  pp_bonds *b = nullptr;
  pp_solid *s = nullptr;
  pp_csr pat{};
  std::vector<int> dof;  // point-major, −1 for the held bottom rows
  int nd = 0;
  int64_t maxrow = 0;    // longest pattern row: 2×2 blocks a tangent row can fill
  ~lattice() {
    pp_csr_free(&pat);
    pp_solid_destroy(&s);
    pp_bonds_destroy(&b);
    pp_cells_destroy(&c);
    pp_points_destroy(&p);
  }
  bool build(pp_idx side, double h) {
    const pp_idx ns[3] = {side, side, 1};
    const double horizon = 3.05 * h;
    if (pp_points_block(2, ns, h, &p) || pp_cells_renumber(p, horizon, &c) ||
        pp_bonds_build(p, c, horizon, PP_PARTIAL_NONE, nullptr, 0, &b) ||
        pp_solid_create(p, b, 7e8, 1.5e8, 1, &s) || pp_solid_pattern(s, &pat))
      return false;
    dof.assign(static_cast<size_t>(p->n) * 2, -1);
    for (pp_idx i = 0; i < p->n; ++i)
      if (p->x[1][i] > 3.0 * h)
        for (int a = 0; a < 2; ++a) dof[static_cast<size_t>(i) * 2 + a] = nd++;
    for (pp_idx i = 0; i < p->n; ++i) maxrow = std::max(maxrow, pat.ptr[i + 1] - pat.ptr[i]);
    return true;
  }
  // Symmetric part of the full tangent rows of `pts` (2×2 blocks), as (row dof, col dof, v).
  void rows(const std::vector<pp_idx> &pts, std::vector<double> &blocks, std::vector<int> &pos,
            std::vector<std::vector<double>> &out) {
    pp_solid_prepare_tangent(s);
    out.assign(pts.size(), {});
    for (size_t k = 0; k < pts.size(); ++k) {
      const pp_idx i = pts[k];
      pp_solid_tangent_row(s, &pat, i, nullptr, pos.data(), blocks.data());
      const int64_t len = pat.ptr[i + 1] - pat.ptr[i];
      out[k].assign(blocks.begin(), blocks.begin() + len * 4);
    }
  }
};

// The upper triangle of the tangent over the free DOFs, CHOLMOD-owned (stype 1).
cholmod_sparse *assemble(lattice &L, cholmod_common *cm) {
  std::vector<int> pos(static_cast<size_t>(L.p->n), -1);
  std::vector<double> blk(static_cast<size_t>(L.maxrow) * 4);
  cholmod_triplet *T = cholmod_allocate_triplet(L.nd, L.nd, L.pat.ptr[L.p->n] * 4, 1,
                                                CHOLMOD_REAL, cm);
  auto *ti = static_cast<int *>(T->i), *tj = static_cast<int *>(T->j);
  auto *tx = static_cast<double *>(T->x);
  size_t z = 0;
  pp_solid_prepare_tangent(L.s);
  for (pp_idx i = 0; i < L.p->n; ++i) {
    pp_solid_tangent_row(L.s, &L.pat, i, nullptr, pos.data(), blk.data());
    for (int64_t e = L.pat.ptr[i]; e < L.pat.ptr[i + 1]; ++e)
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          const int r = L.dof[static_cast<size_t>(i) * 2 + a];
          const int c = L.dof[static_cast<size_t>(L.pat.col[e]) * 2 + b];
          if (r < 0 || c < 0 || r > c) continue;
          ti[z] = r, tj[z] = c, tx[z] = blk[static_cast<size_t>(e - L.pat.ptr[i]) * 4 + a * 2 + b];
          ++z;
        }
  }
  T->nnz = z;
  cholmod_sparse *A = cholmod_triplet_to_sparse(T, z, cm);
  cholmod_free_triplet(&T, cm);
  return A;
}

void BM_updown_vs_refactor(benchmark::State &state) {
  const int pairs = static_cast<int>(state.range(0));
  const pp_idx side = 141;
  const double h = 1e-3;
  for (auto _ : state) {
    lattice L;
    if (!L.build(side, h)) {
      state.SkipWithError(pp_error_message());
      return;
    }
    cholmod_common cm;
    cholmod_start(&cm);
    cholmod_sparse *A0 = assemble(L, &cm);
    cholmod_factor *F = cholmod_analyze(A0, &cm);
    cholmod_factorize(A0, F, &cm);
    std::vector<int> inv(static_cast<size_t>(L.nd));
    for (int k = 0; k < L.nd; ++k) inv[static_cast<int *>(F->Perm)[k]] = k;

    // the line of points to pull, and their candidate rows (within 2δ + Δ of the line)
    std::vector<pp_idx> line;
    const double xc = (side / 2 + 0.5) * h, yc = (side / 2 + 0.5) * h;
    for (pp_idx i = 0; i < L.p->n; ++i)
      if (std::fabs(L.p->x[0][i] - xc) < 1e-9 &&
          std::fabs(L.p->x[1][i] - yc) < (pairs / 2 + 0.6) * h &&
          static_cast<int>(line.size()) < pairs)
        line.push_back(i);
    std::vector<double> u(static_cast<size_t>(L.p->n) * 2, 0.0), blk, lam;
    std::vector<int> pos(static_cast<size_t>(L.p->n), -1);
    blk.resize(static_cast<size_t>(L.maxrow) * 4);
    // each update column: its values and its rows in the factor's order
    std::vector<std::vector<double>> cols_up, cols_dn;
    std::vector<std::vector<int>> rows_up, rows_dn;
    int64_t broken = 0;
    for (pp_idx j : line) {
      std::vector<pp_idx> pts;
      for (pp_idx i = 0; i < L.p->n; ++i)
        if (std::hypot(L.p->x[0][i] - L.p->x[0][j], L.p->x[1][i] - L.p->x[1][j]) < 7.2 * h)
          pts.push_back(i);
      std::vector<std::vector<double>> before, after;
      L.rows(pts, blk, pos, before);
      std::fill(u.begin(), u.end(), 0.0);
      u[static_cast<size_t>(j) * 2] = 1e-6;
      broken += pp_solid_break(L.s, u.data(), 0.9e-6 / h, 0);
      L.rows(pts, blk, pos, after);
      // ΔK on the touched free DOFs, symmetrised
      std::vector<int> tdof, slot(static_cast<size_t>(L.nd), -1);
      struct ent { int r, c; double v; };
      std::vector<ent> d;
      for (size_t k = 0; k < pts.size(); ++k) {
        const pp_idx i = pts[k];
        for (int64_t e = L.pat.ptr[i]; e < L.pat.ptr[i + 1]; ++e)
          for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) {
              const size_t q = static_cast<size_t>(e - L.pat.ptr[i]) * 4 + a * 2 + b;
              const double v = after[k][q] - before[k][q];
              const int r = L.dof[static_cast<size_t>(i) * 2 + a];
              const int c = L.dof[static_cast<size_t>(L.pat.col[e]) * 2 + b];
              if (v == 0.0 || r < 0 || c < 0) continue;
              for (int x : {r, c})
                if (slot[x] < 0) slot[x] = static_cast<int>(tdof.size()), tdof.push_back(x);
              d.push_back({r, c, v});
            }
      }
      const int nt = static_cast<int>(tdof.size());
      if (nt == 0) continue;
      std::vector<double> D(static_cast<size_t>(nt) * nt, 0.0), w(nt);
      for (const ent &x : d) {
        D[static_cast<size_t>(slot[x.r]) * nt + slot[x.c]] += 0.5 * x.v;
        D[static_cast<size_t>(slot[x.c]) * nt + slot[x.r]] += 0.5 * x.v;
      }
      int lwork = -1, info = 0;
      double wq = 0;
      dsyev_("V", "U", &nt, D.data(), &nt, w.data(), &wq, &lwork, &info);
      lwork = static_cast<int>(wq);
      std::vector<double> work(static_cast<size_t>(lwork));
      dsyev_("V", "U", &nt, D.data(), &nt, w.data(), work.data(), &lwork, &info);
      double wmax = 0;
      for (double x : w) wmax = std::max(wmax, std::fabs(x));
      for (int k = 0; k < nt; ++k) {
        if (std::fabs(w[k]) <= 1e-12 * wmax) continue;
        std::vector<double> v(static_cast<size_t>(nt));
        const double sw = std::sqrt(std::fabs(w[k]));
        for (int r = 0; r < nt; ++r) v[r] = sw * D[static_cast<size_t>(k) * nt + r];
        std::vector<int> rr(tdof.size());
        for (int r = 0; r < nt; ++r) rr[r] = inv[tdof[r]];
        (w[k] > 0 ? cols_up : cols_dn).push_back(v);
        (w[k] > 0 ? rows_up : rows_dn).push_back(rr);
      }
    }
    const int rank = static_cast<int>(cols_up.size() + cols_dn.size());

    // the update path: to LDL', then the columns 8 at a time (updates, then downdates)
    cholmod_factor *G = cholmod_copy_factor(F, &cm);
    double t0 = wall();
    cholmod_change_factor(CHOLMOD_REAL, 0, 0, 0, 1, G, &cm);
    const double t_convert = wall() - t0;
    auto lnz = [&](const cholmod_factor *f) {
      double z = 0;
      for (size_t j = 0; j < f->n; ++j) z += static_cast<const int *>(f->nz)[j];
      return z;
    };
    const double nz_before = lnz(G);
    double t_updown = 0;
    for (int up = 1; up >= 0; --up) {
      auto &C = up ? cols_up : cols_dn;
      auto &R = up ? rows_up : rows_dn;
      for (size_t k0 = 0; k0 < C.size(); k0 += 8) {
        const size_t k1 = std::min(C.size(), k0 + 8);
        size_t nz = 0;
        for (size_t k = k0; k < k1; ++k) nz += C[k].size();
        cholmod_sparse *S = cholmod_allocate_sparse(L.nd, k1 - k0, nz, 1, 1, 0, CHOLMOD_REAL, &cm);
        auto *sp = static_cast<int *>(S->p), *si = static_cast<int *>(S->i);
        auto *sx = static_cast<double *>(S->x);
        size_t at = 0;
        sp[0] = 0;
        for (size_t k = k0; k < k1; ++k) {
          std::vector<size_t> o(R[k].size());
          for (size_t q = 0; q < o.size(); ++q) o[q] = q;
          std::sort(o.begin(), o.end(), [&](size_t a, size_t b) { return R[k][a] < R[k][b]; });
          for (size_t q : o) si[at] = R[k][q], sx[at] = C[k][q], ++at;
          sp[k - k0 + 1] = static_cast<int>(at);
        }
        t0 = wall();
        cholmod_updown(up, S, G, &cm);
        t_updown += wall() - t0;
        cholmod_free_sparse(&S, &cm);
      }
    }
    state.SetIterationTime(t_convert + t_updown);
    const double nz_after = lnz(G);

    // the comparison: refactorise the broken matrix; solve once with each factor
    cholmod_sparse *A1 = assemble(L, &cm);
    cholmod_factor *H = cholmod_copy_factor(F, &cm);
    t0 = wall();
    cholmod_factorize(A1, H, &cm);
    const double t_refactor = wall() - t0;
    cholmod_dense *rhs = cholmod_zeros(L.nd, 1, CHOLMOD_REAL, &cm);
    for (int k = 0; k < L.nd; ++k) static_cast<double *>(rhs->x)[k] = std::sin(0.37 * k);
    t0 = wall();
    cholmod_dense *xg = cholmod_solve(CHOLMOD_A, G, rhs, &cm);
    const double t_sg = wall() - t0;
    t0 = wall();
    cholmod_dense *xh = cholmod_solve(CHOLMOD_A, H, rhs, &cm);
    const double t_sh = wall() - t0;
    double num = 0, den = 0;
    for (int k = 0; k < L.nd; ++k) {
      const double a = static_cast<double *>(xg->x)[k], b = static_cast<double *>(xh->x)[k];
      num += (a - b) * (a - b), den += b * b;
    }
    if (cm.status != CHOLMOD_OK) state.SkipWithError("CHOLMOD reported a problem");
    state.counters["pairs_broken"] = static_cast<double>(broken / 2);
    state.counters["rank"] = rank;
    state.counters["convert_s"] = t_convert;
    state.counters["updown_s"] = t_updown;
    state.counters["refactorise_s"] = t_refactor;
    state.counters["solve_simplicial_s"] = t_sg;
    state.counters["solve_supernodal_s"] = t_sh;
    state.counters["rel_diff"] = std::sqrt(num / den);
    state.counters["nnz_factor"] = static_cast<double>(F->xsize);
    state.counters["fill_added"] = nz_after - nz_before;
    cholmod_free_dense(&xg, &cm);
    cholmod_free_dense(&xh, &cm);
    cholmod_free_dense(&rhs, &cm);
    cholmod_free_factor(&G, &cm);
    cholmod_free_factor(&H, &cm);
    cholmod_free_factor(&F, &cm);
    cholmod_free_sparse(&A0, &cm);
    cholmod_free_sparse(&A1, &cm);
    cholmod_finish(&cm);
  }
}

}  // namespace

BENCHMARK(BM_updown_vs_refactor)
    ->Name("cholmod/updown_vs_refactor")
    ->Arg(1)->Arg(8)->Arg(40)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(1);
