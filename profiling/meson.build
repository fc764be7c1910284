# profiling/: tools behind the scaling and bandwidth figures (built with -Dbenchmarks=true).
executable('periporo-stream', 'stream.c', dependencies: [omp])
executable('periporo-plot-csv', 'plot_csv.c', dependencies: [periporo_dep])
executable('periporo-blas-threads', 'blas_threads.c', dependencies: [omp, openblas])
