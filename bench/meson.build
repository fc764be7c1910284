# Google Benchmark cases over the C kernels (a thin C++ shim: the C headers in extern "C").
# Built only with -Dbenchmarks=true.  Run: build/bench/periporo-bench --benchmark_format=json
benchmark = dependency('benchmark', required: true)
executable('periporo-bench', ['bench_main.cc', 'bench_cholesky.cc', 'bench_updown.cc'],
  dependencies: [periporo_dep, benchmark],
  cpp_args: ['-Wno-pedantic'])
