// bench/bench_main.cc — Google Benchmark cases over periporo's C kernels.
//
// Every case reports rates as counters (points/s, bonds/s) and the storage it builds; the
// context records the version and the OpenMP thread count (set it with OMP_NUM_THREADS).
// Cases:
//   neighbours/bar3d    cell list + bond build of the paper's 3D bar (22,500 points)
//   neighbours/block1m  the same for a 100^3 lattice block (10^6 points, ~118 M bonds)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

extern "C" {
#include "periporo/bonds.h"
#include "periporo/cells.h"
#include "periporo/error.h"
#include "periporo/model.h"
#include "periporo/points.h"
#include "periporo/scene.h"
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

}  // namespace

BENCHMARK(BM_neighbours_bar3d)->Name("neighbours/bar3d")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_neighbours_block1m)
    ->Name("neighbours/block1m")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

int main(int argc, char **argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("periporo_version", PP_VERSION);
  benchmark::AddCustomContext("omp_threads", std::to_string(threads()));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
