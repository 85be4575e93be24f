# Fuzz targets, one per parser (docs/fuzzing.md). With -Dfuzzing=true (clang,
# bench/fuzz.sh) each is a libFuzzer binary whose parser sources are compiled
# in with coverage instrumentation; otherwise each is linked with a replay
# driver and a test runs every file of fuzz/corpus/<target>/ (the seeds and
# the reproducers of the bugs found) through it.
fuzzing = get_option('fuzzing')
if fuzzing and cxx.get_id() != 'clang'
  error('-Dfuzzing=true needs clang (CC=clang CXX=clang++ meson setup ...)')
endif

fuzz_inc = include_directories('../lib', '../tools', '../metadata', '../metadata/ppd')
fuzz_meta_sources = ppdmeta_sources + [ppdmeta_enum_c, ppdmeta_enum_h]

# name: [harness, the parser's sources, their dependencies]. The sources are
# compiled into each target rather than linked from libppd, so that only
# the parser is instrumented for coverage and the targets build in minutes.
fuzz_targets = {
  'json' : ['fuzz_json.cpp', files('../lib/ppd/json.cpp'), []],
  'scenario' : ['fuzz_scenario.cpp', files('../lib/ppd/json.cpp', '../lib/ppd/file.cpp', '../lib/ppd/sim/scenario.cpp'),
    [opencv_dep, eigen_dep]],
  'event-model' : ['fuzz_event_model.cpp',
    files('../lib/ppd/json.cpp', '../lib/ppd/file.cpp', '../lib/ppd/events/recogniser.cpp', '../lib/ppd/events/definitions.cpp',
      '../lib/ppd/events/subevents.cpp', '../lib/ppd/vocabulary.cpp',
      '../lib/ppd/events/str_tree.cpp', '../lib/ppd/events/interval.cpp'),
    [opencv_dep, eigen_dep]],
  'calibration' : ['fuzz_calibration.cpp', files('../lib/ppd/odometry/kitti.cpp', '../lib/ppd/camera.cpp'),
    [opencv_dep, eigen_dep]],
  'meta-json' : ['fuzz_meta_json.cpp', fuzz_meta_sources, ppdmeta_deps],
  'serve-api' : ['fuzz_serve_api.cpp',
    files('../lib/ppd/json.cpp', '../lib/ppd/diary/diary.cpp', '../lib/ppd/diary/sqlite_backend.cpp',
      '../lib/ppd/diary/postgres_absent.cpp', '../lib/ppd/diary/export.cpp', '../lib/ppd/diary/event_json.cpp',
      '../tools/serve/api.cpp', '../tools/serve/clip_files.cpp'),
    [sqlite_dep, opencv_dep, eigen_dep, soup_dep, glib_dep]],
}

# A replayed input that asks for gigabytes is a finding as it is when
# fuzzing (-rss_limit_mb=2048), not something the machine may just grant.
fuzz_env = test_env
fuzz_env.set('ASAN_OPTIONS', 'detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0:max_allocation_size_mb=2048')

# GCC's -fsanitize=undefined leaves out float-cast-overflow (clang's has
# it): a reproducer of such a bug must fail the replay in the sanitized builds too.
replay_args = []
if get_option('b_sanitize').contains('undefined')
  replay_args = cxx.get_supported_arguments('-fsanitize=float-cast-overflow')
endif

foreach name, t : fuzz_targets
  if fuzzing
    exe = executable('fuzz-' + name, t[0], t[1],
      include_directories : fuzz_inc,
      c_args : ['-fsanitize=fuzzer-no-link', '-DG_LOG_DOMAIN="ppdmeta"'],
      cpp_args : ['-fsanitize=fuzzer-no-link'],
      link_args : ['-fsanitize=fuzzer'],
      dependencies : t[2])
  else
    exe = executable('fuzz-' + name, t[0], t[1], 'replay_main.cpp',
      include_directories : fuzz_inc,
      c_args : ['-DG_LOG_DOMAIN="ppdmeta"'],
      cpp_args : replay_args,
      link_args : replay_args,
      dependencies : t[2])
    test('fuzz-replay-' + name, exe,
      args : [meson.current_source_dir() / 'corpus' / name],
      env : fuzz_env, timeout : 120)
  endif
endforeach
