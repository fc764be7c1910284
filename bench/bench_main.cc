// bench/bench_main.cc — Google Benchmark cases over periporo's C kernels.
//
// Every case reports rates as counters (points/s, bonds/s) and the storage it builds; the
// context records the version and the OpenMP thread count (set it with OMP_NUM_THREADS).
// Cases:
//   neighbours/bar3d    cell list + bond build of the paper's 3D bar (22,500 points)
//   neighbours/block1m  the same for a 100^3 lattice block (10^6 points, ~118 M bonds)
//   lps_residual/bar3d  one LPS force evaluation (dilatation + force passes) on the bar
//   lps_tangent/bar3d   the tangent's point blocks of every row (upper part) of the bar
//   lps_residual_moments/bar3d, lps_tangent_moments/bar3d  the same with the surface
//                       correction's bond weights (discretization.surface_correction)
//   mech_solve/oblique2d assembly + factorisation + solve of the dry wing-crack specimen
//   flow_residual/bar3d  one evaluation of the nonlocal Darcy inflow Q on the bar
//   flow_conductivity/bar3d  k_r at the points and the bonds' conductances c_ij / x
//   flow_jvp/bar3d       the rate's derivative along a pressure change (what the flow
//                        stage's GMRES applies once per Krylov iteration)
//   flow_matrix/bar3d    the values of the conductance matrix (pattern built once)
//   coupled_step/bar3d   one whole coupled step of the bar at the paper's 1 s (predictor,
//                        mechanics Newton, breakage check, flow stage, history row)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

extern "C" {
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/cholesky.h"
#include "periporo/error.h"
#include "periporo/fluid.h"
#include "periporo/model.h"
#include "periporo/points.h"
#include "periporo/newton.h"
#include "periporo/scene.h"
#include "periporo/solid.h"
#include "periporo/stepper.h"
#include "periporo/surface.h"
#include "pp_config.h"
}

#ifdef _OPENMP
#include <omp.h>
#endif

namespace {

int threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// Time cells + bonds over an already generated cloud (in cell order).
void time_neighbours(benchmark::State &state, pp_points *p, double horizon) {
  int64_t bonds = 0;
  double bpb = 0;
  for (auto _ : state) {
    pp_cells *c = nullptr;
    pp_bonds *b = nullptr;
    if (pp_cells_build(p, horizon, &c) || pp_bonds_build(p, c, horizon, PP_PARTIAL_NONE, nullptr, 0, &b)) {
      state.SkipWithError(pp_error_message());
      pp_cells_destroy(&c);
      break;
    }
    bonds = b->nbonds;
    bpb = pp_bonds_bytes_per_bond(b);
    pp_bonds_destroy(&b);
    pp_cells_destroy(&c);
  }
  state.counters["points"] = static_cast<double>(p->n);
  state.counters["bonds"] = static_cast<double>(bonds);
  state.counters["bytes_per_bond"] = bpb;
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(p->n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bonds_per_s"] =
      benchmark::Counter(static_cast<double>(bonds), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads();
}

void BM_neighbours_bar3d(benchmark::State &state) {
  std::string path = std::string(PP_INPUTS_DIR) + "/desiccation_bar_3d.yaml";
  pp_scene *s = nullptr;
  pp_points *p = nullptr;
  pp_cells *c = nullptr;
  if (pp_scene_load(path.c_str(), nullptr, 0, &s) || pp_points_from_scene(s, &p) ||
      pp_cells_renumber(p, s->disc.horizon_ratio * s->disc.spacing, &c)) {
    state.SkipWithError(pp_error_message());
  } else {
    time_neighbours(state, p, s->disc.horizon_ratio * s->disc.spacing);
  }
  pp_cells_destroy(&c);
  pp_points_destroy(&p);
  pp_scene_destroy(&s);
}

void BM_neighbours_block1m(benchmark::State &state) {
  const pp_idx ns[3] = {100, 100, 100};
  const double h = 1e-3, horizon = 3.05 * h;
  pp_points *p = nullptr;
  pp_cells *c = nullptr;
  if (pp_points_block(3, ns, h, &p) || pp_cells_renumber(p, horizon, &c)) {
    state.SkipWithError(pp_error_message());
  } else {
    time_neighbours(state, p, horizon);
  }
  pp_cells_destroy(&c);
  pp_points_destroy(&p);
}

// The bar's model and solid, built once per process.
struct bar_model {
  pp_scene *s = nullptr;
  pp_model *m = nullptr;
  pp_solid *solid = nullptr;
  bool ok = false;
  explicit bar_model(const char *scene, bool corrected = false) {
    std::string path = std::string(PP_INPUTS_DIR) + "/" + scene;
    ok = pp_scene_load(path.c_str(), nullptr, 0, &s) == 0 && pp_model_build(s, 0, &m) == 0 &&
         pp_solid_create(m->points, m->bonds, s->mat.bulk_modulus, s->mat.shear_modulus, 1,
                         &solid) == 0;
    if (ok && corrected) {
      std::vector<double> w(static_cast<size_t>(m->bonds->nbonds));
      ok = pp_surface_weights(m->points, m->bonds, w.data(), nullptr) == 0 &&
           pp_solid_set_weights(solid, w.data()) == 0;
    }
    if (ok) pp_solid_set_q(solid, nullptr);
  }
  ~bar_model() {
    pp_solid_destroy(&solid);
    pp_model_destroy(&m);
    pp_scene_destroy(&s);
  }
};

void bond_counters(benchmark::State &state, double nb, double bytes) {
  state.counters["bonds"] = nb;
  state.counters["bonds_per_s"] = benchmark::Counter(nb, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bonds_per_s_per_thread"] =
      benchmark::Counter(nb / threads(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["stream_bytes_per_s"] =
      benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads();
}

void lps_residual(benchmark::State &state, bool corrected) {
  bar_model bm("desiccation_bar_3d.yaml", corrected);
  if (!bm.ok) {
    state.SkipWithError(pp_error_message());
    return;
  }
  const pp_points *p = bm.m->points;
  std::vector<double> u(static_cast<size_t>(p->n) * 3), f(u.size());
  for (size_t k = 0; k < u.size(); ++k) u[k] = 1e-6 * static_cast<double>((k * 7919) % 1000) / 1000.0;
  for (auto _ : state) {
    pp_solid_force(bm.solid, u.data(), f.data());
    benchmark::DoNotOptimize(f.data());
  }
  const double nb = static_cast<double>(bm.m->bonds->nbonds);
  // streamed per bond and pass: partner (4 B), length class (1 B), state (1 B)
  // (with the weights: own 4 B in both passes, the partner's 4 B in the force pass)
  const double bytes = 2.0 * nb * 6.0 + (corrected ? 3.0 * nb * 4.0 : 0.0) +
                       static_cast<double>(p->n) * (2 * 24 + 6 * 8);
  bond_counters(state, nb, bytes);
}
void BM_lps_residual_bar3d(benchmark::State &state) { lps_residual(state, false); }
void BM_lps_residual_moments_bar3d(benchmark::State &state) { lps_residual(state, true); }

void lps_tangent(benchmark::State &state, bool corrected) {
  bar_model bm("desiccation_bar_3d.yaml", corrected);
  pp_csr pat{};
  if (!bm.ok || pp_solid_pattern(bm.solid, &pat)) {
    state.SkipWithError(pp_error_message());
    return;
  }
  const pp_idx n = bm.m->points->n;
  int64_t maxrow = 0;
  for (pp_idx i = 0; i < n; ++i) maxrow = std::max<int64_t>(maxrow, pat.ptr[i + 1] - pat.ptr[i]);
  std::vector<pp_idx> rank(static_cast<size_t>(n)); // upper rows: the half a solver fills
  for (pp_idx i = 0; i < n; ++i) rank[static_cast<size_t>(i)] = i;
  for (auto _ : state) {
    pp_solid_prepare_tangent(bm.solid);
#pragma omp parallel
    {
      std::vector<int32_t> pos(static_cast<size_t>(n), -1);
      std::vector<double> blocks(static_cast<size_t>(maxrow) * 9);
#pragma omp for schedule(dynamic, 64)
      for (pp_idx i = 0; i < n; ++i)
        pp_solid_tangent_row(bm.solid, &pat, i, rank.data(), pos.data(), blocks.data());
    }
  }
  state.counters["pattern_nnz_blocks"] = static_cast<double>(pat.nnz);
  state.counters["rows_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads();
  pp_csr_free(&pat);
}
void BM_lps_tangent_bar3d(benchmark::State &state) { lps_tangent(state, false); }
void BM_lps_tangent_moments_bar3d(benchmark::State &state) { lps_tangent(state, true); }

// Newton callbacks over the solid alone (no loads: residual = V f).
struct solid_ctx {
  pp_solid *s;
  const pp_points *p;
  pp_csr pat;
};
void cb_res(void *c, const double *u, double *F) {
  auto *x = static_cast<solid_ctx *>(c);
  pp_solid_force(x->s, u, F);
  for (pp_idx i = 0; i < x->p->n; ++i)
    for (int a = 0; a < x->p->dim; ++a) F[static_cast<size_t>(i) * x->p->dim + a] *= x->p->vol[i];
}
void cb_prep(void *c) { pp_solid_prepare_tangent(static_cast<solid_ctx *>(c)->s); }
void cb_row(void *c, pp_idx i, const pp_idx *rank, int32_t *pos, double *blocks) {
  auto *x = static_cast<solid_ctx *>(c);
  pp_solid_tangent_row(x->s, &x->pat, i, rank, pos, blocks);
}

void BM_mech_solve_oblique2d(benchmark::State &state) {
  bar_model bm("oblique_crack_2d.yaml");
  solid_ctx c{bm.solid, bm.ok ? bm.m->points : nullptr, {}};
  if (!bm.ok || pp_solid_pattern(bm.solid, &c.pat)) {
    state.SkipWithError(pp_error_message());
    return;
  }
  const pp_points *p = bm.m->points;
  const size_t nd = static_cast<size_t>(p->n) * 2;
  std::vector<uint8_t> presc(nd, 0);
  std::vector<double> u(nd, 0.0);
  for (pp_idx i = 0; i < p->n; ++i) {  // pull the two corners apart by 30 µm
    bool lo = p->x[0][i] < 10e-3 && p->x[1][i] < 10e-3;
    bool hi = p->x[0][i] > 0.131 && p->x[1][i] > 0.131;
    if (lo || hi)
      for (int a = 0; a < 2; ++a) presc[static_cast<size_t>(i) * 2 + a] = 1, u[static_cast<size_t>(i) * 2 + a] = hi ? 3e-5 : -3e-5;
  }
  pp_newton_problem prob{&c, 2, p->n, &c.pat, cb_res, cb_prep, cb_row};
  pp_newton_opts o{1e-8, 0, 5, 0, 40, 0, 0, 0};
  pp_newton *nw = nullptr;
  if (pp_newton_create(&prob, presc.data(), &o, &nw)) {
    state.SkipWithError(pp_error_message());
    pp_csr_free(&c.pat);
    return;
  }
  std::vector<double> u0 = u;
  for (auto _ : state) {
    u = u0;
    pp_newton_invalidate(nw);
    if (pp_newton_solve(nw, u.data(), 1.0)) state.SkipWithError(pp_error_message());
  }
  pp_newton_stats st = pp_newton_get_stats(nw);
  pp_chol_stats cs = pp_newton_chol_stats(nw);
  const double it = static_cast<double>(st.factorisations > 0 ? st.factorisations : 1);
  state.counters["nnz_matrix"] = static_cast<double>(cs.nnz_matrix);
  state.counters["nnz_factor"] = static_cast<double>(cs.nnz_factor);
  state.counters["assembly_s"] = st.t_assembly / it;
  state.counters["factorise_s"] = st.t_factorise / it;
  state.counters["solve_s"] = st.t_solve / static_cast<double>(st.direct_solves > 0 ? st.direct_solves : 1);
  state.counters["factor_GFlop_per_s"] = cs.flops_factor * it / st.t_factorise * 1e-9;
  state.counters["threads"] = threads();
  pp_newton_destroy(&nw);
  pp_csr_free(&c.pat);
}

// The bar's flow state at its initial suction, built once per case.
struct bar_flow {
  bar_model bm{"desiccation_bar_3d.yaml"};
  pp_flow *flow = nullptr;
  std::vector<double> p;
  int64_t bonds = 0;  // directed bonds the kernels visit (rows of porous points)
  bool ok = false;
  bar_flow() {
    if (!bm.ok) return;
    const pp_scene *s = bm.s;
    pp_flow_params par{};
    par.ret = {s->mat.retention.n, s->mat.retention.m, s->mat.retention.air_entry,
               s->mat.retention.residual, s->mat.retention.maximum};
    par.conductivity = s->mat.hydraulic_conductivity;
    par.water_density = s->mat.water_density;
    par.gravity = 9.81;
    par.viscosity = s->mat.water_viscosity;
    const pp_points *pt = bm.m->points;
    if (pp_flow_create(pt, bm.m->bonds, &par, 0, &flow)) return;
    p.resize(static_cast<size_t>(pt->n));
    for (pp_idx i = 0; i < pt->n; ++i) {  // the initial suction, perturbed
      p[static_cast<size_t>(i)] = -s->init.suction * (1.0 + 0.1 * static_cast<double>((i * 7919) % 100) / 100.0);
      if (pt->flags[i] & PP_PT_POROUS) bonds += bm.m->bonds->ptr[i + 1] - bm.m->bonds->ptr[i];
    }
    pp_flow_update_conductivity(flow, p.data(), nullptr, nullptr, nullptr, 0.5);
    ok = true;
  }
  ~bar_flow() { pp_flow_destroy(&flow); }
};

void BM_flow_residual_bar3d(benchmark::State &state) {
  bar_flow bf;
  if (!bf.ok) {
    state.SkipWithError(pp_error_message());
    return;
  }
  std::vector<double> Q(bf.p.size());
  for (auto _ : state) {
    pp_flow_rate(bf.flow, bf.p.data(), Q.data());
    benchmark::DoNotOptimize(Q.data());
  }
  // streamed per bond: partner (4 B), conductance (8 B), length class (1 B)
  const double nb = static_cast<double>(bf.bonds);
  bond_counters(state, nb, nb * 13.0 + static_cast<double>(bf.p.size()) * (3 * 8 + 1 + 8));
}

void BM_flow_conductivity_bar3d(benchmark::State &state) {
  bar_flow bf;
  if (!bf.ok) {
    state.SkipWithError(pp_error_message());
    return;
  }
  for (auto _ : state) {
    pp_flow_update_conductivity(bf.flow, bf.p.data(), nullptr, nullptr, nullptr, 0.5);
    benchmark::DoNotOptimize(bf.flow->chat);
  }
  // per bond: partner (4 B), fixed geometric part read (8 B), conductance written (8 B)
  const double nb = static_cast<double>(bf.bonds);
  bond_counters(state, nb, nb * 20.0 + static_cast<double>(bf.p.size()) * 24.0);
}

void BM_flow_jvp_bar3d(benchmark::State &state) {
  bar_flow bf;
  if (!bf.ok) {
    state.SkipWithError(pp_error_message());
    return;
  }
  const size_t n = bf.p.size();
  std::vector<double> dkr(n), z(n), dQ(n);
  pp_flow_dkr(bf.flow, bf.p.data(), dkr.data());
  for (size_t i = 0; i < n; ++i) z[i] = 1e3 * static_cast<double>((i * 104729) % 200 - 100) / 100.0;
  for (auto _ : state) {
    pp_flow_rate_jvp(bf.flow, bf.p.data(), dkr.data(), z.data(), dQ.data());
    benchmark::DoNotOptimize(dQ.data());
  }
  // streamed per bond: partner (4 B), conductance (8 B), geometric part (8 B), length class
  // (1 B); per point p, z, dk_r, k_r, V, flags, dQ
  const double nb = static_cast<double>(bf.bonds);
  bond_counters(state, nb, nb * 21.0 + static_cast<double>(n) * (6 * 8 + 1));
}

void BM_flow_matrix_bar3d(benchmark::State &state) {
  bar_flow bf;
  if (!bf.ok) {
    state.SkipWithError(pp_error_message());
    return;
  }
  const pp_points *pt = bf.bm.m->points;
  std::vector<int32_t> dof(static_cast<size_t>(pt->n), -1);
  int64_t nd = 0;
  for (pp_idx i = 0; i < pt->n; ++i)
    if (pt->flags[i] & PP_PT_POROUS) dof[static_cast<size_t>(i)] = static_cast<int32_t>(nd++);
  pp_csr a{};
  if (pp_flow_matrix(bf.flow, dof.data(), nd, &a)) {
    state.SkipWithError(pp_error_message());
    return;
  }
  for (auto _ : state) {
    if (pp_flow_matrix(bf.flow, dof.data(), nd, &a)) state.SkipWithError(pp_error_message());
    benchmark::DoNotOptimize(a.val);
  }
  state.counters["nnz"] = static_cast<double>(a.nnz);
  const double nb = static_cast<double>(bf.bonds);
  bond_counters(state, nb, nb * 13.0 + static_cast<double>(a.nnz) * 12.0);
  pp_csr_free(&a);
}

// Whole coupled steps: runs of 1 and 1 + kSteps steps of 1 s from the initial state, side by
// side; their difference over kSteps is the cost of a step in the running state (set-up,
// ordering, analysis and the first factorisation cancel).  No pictures, no field files.
void BM_coupled_step_bar3d(benchmark::State &state) {
  constexpr int kSteps = 16;
  const std::string path = std::string(PP_INPUTS_DIR) + "/desiccation_bar_3d.yaml";
  const char *sets[] = {"output.pictures=false", "output.times=[6 hr]"};
  pp_scene *s = nullptr;
  pp_model *m = nullptr;
  char tmpl[] = "/tmp/periporo-bench-XXXXXX";
  if (pp_scene_load(path.c_str(), sets, 2, &s) || pp_model_build(s, 0, &m) || !mkdtemp(tmpl)) {
    state.SkipWithError(pp_error_message());
    pp_model_destroy(&m);
    pp_scene_destroy(&s);
    return;
  }
  const std::string dir(tmpl);
  pp_run_result r[2] = {};
  for (auto _ : state) {
    double wall[2];
    for (int k = 0; k < 2; ++k) {
      pp_run_opts o{};
      o.quiet = 1;
      o.max_steps = k ? 1 + kSteps : 1;
      const std::string out = dir + (k ? "/long" : "/short");
      const auto t0 = std::chrono::steady_clock::now();
      if (pp_run(s, m, out.c_str(), &o, &r[k])) state.SkipWithError(pp_error_message());
      wall[k] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::filesystem::remove_all(out);
    }
    state.SetIterationTime((wall[1] - wall[0]) / kSteps);
  }
  auto per_step = [&](double a, double b) { return (b - a) / kSteps; };
  state.counters["newton_per_step"] =
      per_step(static_cast<double>(r[0].newton_iterations), static_cast<double>(r[1].newton_iterations));
  state.counters["flow_iterations_per_step"] =
      per_step(static_cast<double>(r[0].flow_iterations), static_cast<double>(r[1].flow_iterations));
  state.counters["factorisations_per_step"] =
      per_step(static_cast<double>(r[0].factorisations), static_cast<double>(r[1].factorisations));
  state.counters["pcg_iterations_per_step"] =
      per_step(static_cast<double>(r[0].pcg_iterations), static_cast<double>(r[1].pcg_iterations));
  state.counters["flow_s_per_step"] = per_step(r[0].wall_flow, r[1].wall_flow);
  state.counters["first_step_s"] = r[0].wall_total;
  state.counters["points"] = static_cast<double>(m->points->n);
  state.counters["threads"] = threads();
  std::filesystem::remove_all(dir);
  pp_model_destroy(&m);
  pp_scene_destroy(&s);
}

}  // namespace

BENCHMARK(BM_coupled_step_bar3d)->Name("coupled_step/bar3d")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);
BENCHMARK(BM_flow_residual_bar3d)->Name("flow_residual/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_flow_conductivity_bar3d)->Name("flow_conductivity/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_flow_jvp_bar3d)->Name("flow_jvp/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_flow_matrix_bar3d)->Name("flow_matrix/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_lps_residual_bar3d)->Name("lps_residual/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_lps_tangent_bar3d)->Name("lps_tangent/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_lps_residual_moments_bar3d)->Name("lps_residual_moments/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_lps_tangent_moments_bar3d)->Name("lps_tangent_moments/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_mech_solve_oblique2d)->Name("mech_solve/oblique2d")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_neighbours_bar3d)->Name("neighbours/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_neighbours_block1m)
    ->Name("neighbours/block1m")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

int main(int argc, char **argv) {
  benchmark::Initialize(&argc, argv);
  pp_chol_serial_blas(); // as periporo run does
  benchmark::AddCustomContext("periporo_version", PP_VERSION);
  benchmark::AddCustomContext("omp_threads", std::to_string(threads()));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
