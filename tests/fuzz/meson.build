# The scene fuzz target and its replay test.
#  - t104-scene-fuzz-replay (always): fuzz_scene.c linked with a plain driver that feeds it the
#    seed corpus and every past crash (regressions/), so the ordinary suite (and its
#    ASan/UBSan run in CI) keeps them fixed.
#  - fuzz_scene (only with -Dfuzz=true and CC=clang): the libFuzzer binary.  The input layer
#    (pp_error.c, pp_units.c, pp_scene*.c: all the loader needs) is compiled again with
#    coverage instrumentation and ASan/UBSan (fuzzer-no-link), as libFuzzer needs the code under
#    test instrumented, not just the target; UBSan findings abort (no recovery) so that
#    libFuzzer records them as crashes.  Run by .ci/run:
#      build-fuzz/tests/fuzz/fuzz_scene -max_total_time=60 CORPUS_COPY tests/fuzz/corpus
replay = executable('t104-scene-fuzz-replay',
  files('../t104-scene-fuzz-replay.c', 'fuzz_scene.c'),
  dependencies: periporo_dep)
test('t104-scene-fuzz-replay', replay, suite: 'quick',
  workdir: meson.current_source_dir() / '..', timeout: 300)

fuzz_built = false
if get_option('fuzz')
  if meson.get_compiler('c').get_id() != 'clang'
    warning('-Dfuzz=true needs clang (libFuzzer): configure with CC=clang; fuzz_scene not built')
  else
    san = ['-fsanitize=address,undefined', '-fno-sanitize-recover=undefined',
           '-fno-omit-frame-pointer', '-g']
    fs = import('fs')
    scene_srcs = []
    foreach f : srcs
      n = fs.name(f)
      if n.startswith('pp_scene') or n == 'pp_error.c' or n == 'pp_units.c'
        scene_srcs += f
      endif
    endforeach
    scene_deps = [yaml, cc.find_library('m', required: false)]
    libperiporo_fuzz = static_library('periporo-scene-fuzz', scene_srcs,
      include_directories: inc,
      dependencies: scene_deps,
      c_args: san + ['-fsanitize=fuzzer-no-link'])
    executable('fuzz_scene', 'fuzz_scene.c',
      include_directories: inc,
      link_with: libperiporo_fuzz,
      dependencies: scene_deps,
      c_args: san + ['-fsanitize=fuzzer'],
      link_args: ['-fsanitize=fuzzer,address,undefined'])
    fuzz_built = true
  endif
endif
summary({'fuzz target': fuzz_built}, section: 'periporo')
