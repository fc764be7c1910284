# One program per test (tNNN-<module>-<topic>.c), numbered by module:
# 0xx the source tree and its documents, 1xx input (units, scene), 2xx geometry (points, cells,
# bonds), 3xx numerics (csr, cholesky, newton), 4xx the solid, 5xx flow and coupling, 6xx
# pictures, 7xx bad input and hard cases, 9xx the command line end to end.  Every test is in the
# suite `quick`; tests/README.md says what each verifies, against what, and why its tolerance.
quick_tests = [
  't101-units',
  't102-scene-errors',
  't103-scene-set',
  't201-points-lattice',
  't202-bonds-brute',
  't203-bonds-lattice',
  't204-bonds-precrack',
  't205-points-jitter',
  't301-csr-predict',
  't302-cholesky',
  't303-newton-reuse',
  't401-solid-lps',
  't402-solid-elastic',
  't411-surface-weights',
  't406-solid-biaxial',
  't408-broken-fluid-force',
  't409-solid-cracks',
  't501-fluid-retention',
  't502-fluid-flow',
  't510-evaporation-undo',
  't512-flow-preconditioner',
  't601-picture',
]

# The layers of src/README.md, held against the code (includes, order, sizes).
test('t001-source-layout', find_program('python3'),
     args: [files('t001-source-layout.py')], suite: 'quick', timeout: 60)
# README's two commands and every link of the READMEs.
test('t002-readme-links', find_program('python3'),
     args: [files('t002-readme-links.py')], suite: 'quick', timeout: 60)

foreach t : quick_tests
  exe = executable(t, t + '.c', dependencies: periporo_dep)
  test(t, exe, suite: 'quick', workdir: meson.current_source_dir(), timeout: 300)
endforeach

# End to end through the executable.
foreach t : ['t403-dynamics', 't404-fracture-energy', 't405-fragments', 't410-cascades', 't412-heterogeneity', 't503-drying-balance', 't504-drying-fv', 't505-drying-restraint', 't506-terzaghi', 't507-mandel', 't508-wing-tips', 't509-bar-top', 't511-wing-direction', 't701-bad-input', 't702-hard-cases', 't901-cli', 't902-run-threads', 't903-restart', 't904-adaptive', 't905-memory']
  exe = executable(t, t + '.c', dependencies: periporo_dep)
  test(t, exe, args: [periporo_exe], suite: 'quick', workdir: meson.current_source_dir(),
       timeout: 900) # whole runs; the sanitizer build is several times slower
endforeach

subdir('fuzz')
