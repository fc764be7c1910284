// bench/bench_cholesky.cc — Google Benchmark cases over the CHOLMOD wrapper (pp_chol_*) and
// the deterministic symmetric product.  Registered here, run by bench_main.cc's main().
//
// Matrix: a 25 x 25 x 24 grid (15,000 nodes, one unknown each) coupling every node to all
// nodes within 2.5 grid spacings (80 neighbours in the interior, ~41 upper nonzeros per row),
// off-diagonals −1/d², diagonal Σ|off| + 0.1 (strictly diagonally dominant, hence SPD).  It
// stands in for a peridynamic tangent: a wide 3D stencil whose factor fill is what matters.
// Cases:
//   cholmod/analyse    ordering + symbolic analysis (counters: nnz_factor, flops_factor)
//   cholmod/factorise  numeric factorisation          (GFlop/s = flops_factor / time)
//   cholmod/solve      one forward/back solve          (solves/s)
//   cholmod/solve_single  the same with the factor rounded to float (pp_chol_set_single)
//   cholmod/pcg_stale  PCG on a perturbed matrix (1 % of couplings zeroed) with the stale
//                      factor to 1e-10                 (iterations per call)
//   symv/upper         y = A x on the upper triangle   (nonzeros/s)
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" {
#include "periporo/cholesky.h"
#include "periporo/csr.h"
#include "periporo/error.h"
}

namespace {

// The benchmark matrix, built once (upper CSR with values; owned by this static).
const pp_csr &wide_stencil() {
  static pp_csr a = [] {
    const int nx = 25, ny = 25, nz = 24, n = nx * ny * nz;
    const int reach = 2;            // |offset| per axis
    const double r2max = 2.5 * 2.5; // radius² in grid spacings
    pp_csr m{};
    m.nrows = m.ncols = n;
    std::vector<int64_t> ptr(n + 1, 0);
    std::vector<pp_idx> col;
    std::vector<double> val;
    std::vector<double> rowsum(n, 0.0);
    // pass 1: off-diagonal upper entries in ascending column order (z, y, x offsets sorted)
    std::vector<std::vector<std::pair<pp_idx, double>>> rows(n);
    for (int i = 0; i < n; ++i) {
      const int x = i % nx, y = i / nx % ny, z = i / (nx * ny);
      for (int dz = -reach; dz <= reach; ++dz)
        for (int dy = -reach; dy <= reach; ++dy)
          for (int dx = -reach; dx <= reach; ++dx) {
            const int d2 = dx * dx + dy * dy + dz * dz;
            if (d2 == 0 || d2 > r2max) continue;
            const int X = x + dx, Y = y + dy, Z = z + dz;
            if (X < 0 || X >= nx || Y < 0 || Y >= ny || Z < 0 || Z >= nz) continue;
            const int j = X + nx * (Y + ny * Z);
            const double v = -1.0 / d2;
            rowsum[i] += -v;
            if (j > i) rows[i].push_back({j, v});
          }
    }
    for (int i = 0; i < n; ++i) {
      col.push_back(i);
      val.push_back(rowsum[i] + 0.1);
      for (auto &e : rows[i]) {
        col.push_back(e.first);
        val.push_back(e.second);
      }
      ptr[i + 1] = static_cast<int64_t>(col.size());
    }
    m.nnz = ptr[n];
    m.ptr = static_cast<int64_t *>(std::malloc(ptr.size() * sizeof(int64_t)));
    m.col = static_cast<pp_idx *>(std::malloc(col.size() * sizeof(pp_idx)));
    m.val = static_cast<double *>(std::malloc(val.size() * sizeof(double)));
    std::memcpy(m.ptr, ptr.data(), ptr.size() * sizeof(int64_t));
    std::memcpy(m.col, col.data(), col.size() * sizeof(pp_idx));
    std::memcpy(m.val, val.data(), val.size() * sizeof(double));
    return m;
  }();
  return a;
}

std::vector<double> rhs(int64_t n) {
  std::vector<double> b(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) b[static_cast<size_t>(i)] = std::sin(0.37 * static_cast<double>(i));
  return b;
}

void matrix_counters(benchmark::State &state, const pp_chol_stats &st) {
  state.counters["n"] = static_cast<double>(st.n);
  state.counters["nnz_matrix"] = static_cast<double>(st.nnz_matrix);
  state.counters["nnz_factor"] = static_cast<double>(st.nnz_factor);
  state.counters["gflop_factor"] = st.flops_factor * 1e-9;
  state.counters["supernodal"] = st.supernodal;
}

void BM_analyse(benchmark::State &state) {
  const pp_csr &a = wide_stencil();
  pp_chol *c = nullptr;
  if (pp_chol_create(&c)) return state.SkipWithError(pp_error_message());
  for (auto _ : state)
    if (pp_chol_analyse(c, &a)) {
      state.SkipWithError(pp_error_message());
      break;
    }
  pp_chol_stats st = pp_chol_get_stats(c);
  matrix_counters(state, st);
  state.SetLabel(st.ordering);
  pp_chol_destroy(&c);
}

void BM_factorise(benchmark::State &state) {
  const pp_csr &a = wide_stencil();
  pp_chol *c = nullptr;
  if (pp_chol_create(&c) || pp_chol_analyse(c, &a)) {
    state.SkipWithError(pp_error_message());
    pp_chol_destroy(&c);
    return;
  }
  for (auto _ : state)
    if (pp_chol_factorise(c, &a)) {
      state.SkipWithError(pp_error_message());
      break;
    }
  pp_chol_stats st = pp_chol_get_stats(c);
  matrix_counters(state, st);
  state.counters["GFlop/s"] =
      benchmark::Counter(st.flops_factor * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(st.ordering);
  pp_chol_destroy(&c);
}

void solve_case(benchmark::State &state, bool single) {
  const pp_csr &a = wide_stencil();
  pp_chol *c = nullptr;
  if (pp_chol_create(&c)) {
    state.SkipWithError(pp_error_message());
    return;
  }
  pp_chol_set_single(c, single ? 1 : 0);
  if (pp_chol_analyse(c, &a) || pp_chol_factorise(c, &a)) {
    state.SkipWithError(pp_error_message());
    pp_chol_destroy(&c);
    return;
  }
  std::vector<double> b = rhs(a.nrows), x(b.size());
  for (auto _ : state) {
    if (pp_chol_solve(c, b.data(), x.data())) {
      state.SkipWithError(pp_error_message());
      break;
    }
    benchmark::DoNotOptimize(x.data());
  }
  matrix_counters(state, pp_chol_get_stats(c));
  state.counters["solves/s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  pp_chol_destroy(&c);
}

void BM_solve(benchmark::State &state) { solve_case(state, false); }
void BM_solve_single(benchmark::State &state) { solve_case(state, true); }

void BM_pcg_stale(benchmark::State &state) {
  const pp_csr &a = wide_stencil();
  pp_chol *c = nullptr;
  if (pp_chol_create(&c) || pp_chol_analyse(c, &a) || pp_chol_factorise(c, &a)) {
    state.SkipWithError(pp_error_message());
    pp_chol_destroy(&c);
    return;
  }
  // perturbed copy: every 100th off-diagonal coupling "breaks" (value 0, diagonals lose it)
  pp_csr a2 = a;
  std::vector<double> v2(a.val, a.val + a.nnz);
  for (pp_idx i = 0; i < a.nrows; ++i)
    for (int64_t k = a.ptr[i] + 1; k < a.ptr[i + 1]; ++k)
      if (k % 100 == 0) {
        const double w = std::fabs(v2[static_cast<size_t>(k)]);
        v2[static_cast<size_t>(k)] = 0;
        v2[static_cast<size_t>(a.ptr[i])] -= w;
        v2[static_cast<size_t>(a.ptr[a.col[k]])] -= w;
      }
  a2.val = v2.data();
  std::vector<double> b = rhs(a.nrows), x(b.size());
  int iters = 0;
  const pp_chol_stats st0 = pp_chol_get_stats(c);
  for (auto _ : state) {
    std::fill(x.begin(), x.end(), 0.0);
    double rel = 0;
    if (pp_chol_pcg(c, &a2, b.data(), x.data(), 1e-10, 200, &iters, &rel)) {
      state.SkipWithError(pp_error_message());
      break;
    }
  }
  const pp_chol_stats st = pp_chol_get_stats(c);
  state.counters["iterations"] = iters;
  state.counters["solves_per_call"] = static_cast<double>(st.solves - st0.solves) / static_cast<double>(st.pcg_calls);
  state.counters["solve_share"] = (st.t_solve - st0.t_solve) / st.t_pcg;
  state.counters["calls/s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  pp_chol_destroy(&c);
}

void BM_symv(benchmark::State &state) {
  const pp_csr &a = wide_stencil();
  std::vector<double> x = rhs(a.nrows), y(x.size());
  for (auto _ : state) {
    if (pp_csr_symv_upper(&a, x.data(), y.data())) {
      state.SkipWithError(pp_error_message());
      break;
    }
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["nnz_per_s"] = benchmark::Counter(static_cast<double>(a.nnz),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(state.iterations() * a.nnz * static_cast<int64_t>(sizeof(double) + sizeof(pp_idx)));
}

}  // namespace

BENCHMARK(BM_analyse)->Name("cholmod/analyse")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_factorise)->Name("cholmod/factorise")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_solve)->Name("cholmod/solve")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_solve_single)->Name("cholmod/solve_single")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_pcg_stale)->Name("cholmod/pcg_stale")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_symv)->Name("symv/upper")->Unit(benchmark::kMicrosecond)->UseRealTime();
