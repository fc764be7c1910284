project('periporo', 'c', 'cpp',
  version: '0.1.0',
  license: 'BSD-3-Clause',
  meson_version: '>= 1.0',
  default_options: [
    'c_std=c11',
    'cpp_std=c++17',
    'buildtype=debugoptimized',
    'warning_level=3',
    'b_ndebug=if-release',
  ])

cc = meson.get_compiler('c')

# ---------------------------------------------------------------- dependencies
# All from Debian packages (.ci/setup installs them on a bare machine).
deps = [cc.find_library('m', required: false)]

omp = dependency('openmp', required: get_option('openmp'))
if omp.found()
  deps += omp
else
  # the pragmas stay in the code; without OpenMP they are (correctly) ignored
  add_project_arguments('-Wno-unknown-pragmas', language: ['c', 'cpp'])
endif

yaml = dependency('yaml-0.1')
deps += yaml

# Debian 12's SuiteSparse 5.12 ships no pkg-config file: fall back to the library and header.
cholmod = dependency('cholmod', required: false)
if not cholmod.found()
  cholmod_lib = cc.find_library('cholmod', required: true)
  if not cc.has_header('suitesparse/cholmod.h')
    error('CHOLMOD header suitesparse/cholmod.h not found: apt-get install libsuitesparse-dev')
  endif
  cholmod = declare_dependency(dependencies: [cholmod_lib,
    cc.find_library('suitesparseconfig', required: true)])
endif
deps += cholmod

openblas = dependency('openblas', required: false)
if not openblas.found()
  openblas = cc.find_library('openblas', required: true)
endif
deps += openblas

cairo = dependency('cairo')
deps += cairo
# cairo's text goes through fontconfig (libcairo2-dev depends on libfontconfig-dev);
# pp_picture_cleanup() calls FcFini so that ASan's leak check stays quiet at exit.
deps += dependency('fontconfig')

# Per-build defines: version, and where the shipped scenes live (so `periporo run` with no
# scene finds the default scene from any working directory of a source build).
conf = configuration_data()
conf.set_quoted('PP_VERSION', meson.project_version())
conf.set_quoted('PP_INPUTS_DIR', meson.project_source_root() / 'inputs')
conf.set('PP_HAVE_OPENMP', omp.found() ? 1 : 0)
configure_file(output: 'pp_config.h', configuration: conf)

inc = include_directories('include', '.')

srcs = []
subdir('src')

libperiporo = static_library('periporo', srcs,
  include_directories: inc,
  dependencies: deps)
periporo_dep = declare_dependency(link_with: libperiporo,
  include_directories: inc,
  dependencies: deps)

periporo_exe = executable('periporo', 'src/cli/main.c',
  dependencies: periporo_dep,
  install: true)

if get_option('tests')
  subdir('tests')
endif

if get_option('benchmarks')
  subdir('bench')
  subdir('profiling')
endif

summary({
  'OpenMP': omp.found(),
  'tests': get_option('tests'),
  'benchmarks': get_option('benchmarks'),
  'sanitizers': get_option('b_sanitize'),
}, section: 'periporo')
