# The test suite: GoogleTest for lib/ and the metadata library, GstHarness and
# pipeline tests for the elements, and a Python test of the GI bindings.
shared_data_dir = meson.project_source_root() / '..' / 'shared' / 'data'

test_env = environment()
test_env.set('GST_PLUGIN_PATH', plugins_build_dir)
test_env.set('GST_REGISTRY_FORK', 'no')   # in-process scan: works under ASan too
test_env.set('PPD_SHARED_DATA', shared_data_dir)
test_env.set('PPD_SOURCE_ROOT', meson.project_source_root())
test_env.set('UBSAN_OPTIONS', 'print_stacktrace=1:halt_on_error=1')
test_env.set('ASAN_OPTIONS', 'detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0')
test_env.set('LSAN_OPTIONS', 'suppressions=' + meson.current_source_dir() / 'lsan.supp' + ':print_suppressions=0')
test_env.set('G_DEBUG', 'fatal-criticals')
# One registry for the suite, away from the user's: the first test to start
# scans the plugins, the rest load the cache (GStreamer writes it atomically).
test_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry.bin')
test_env.set('PPD_TRAIN', ppd_train_exe.full_path())
test_env.set('PPD_DIARY', ppd_diary_exe.full_path())
test_env.set('PPD_EVAL_DIARY', ppd_eval_diary_exe.full_path())
# Uninstrumented programs a test starts (gst-launch-1.0) load our
# instrumented plugin: they need the sanitizer runtimes preloaded.
sanitizer_preload = ''
if get_option('b_sanitize') != 'none'
  sanitizer_preload = run_command(cc, '-print-file-name=libasan.so', check : true).stdout().strip() + ' ' + \
    run_command(cc, '-print-file-name=libubsan.so', check : true).stdout().strip()
  test_env.set('PPD_SANITIZER_PRELOAD', sanitizer_preload)
endif

gst_test_main = static_library('gst-test-main', 'support/gst_test_main.cpp',
  dependencies : [gst_dep, dependency('gtest')])

gtest_nomain = dependency('gtest', main : false)

unit_tests = {
  'lib-camera' : [files('lib/test_camera.cpp'), [libppd_dep, gtest_dep]],
  'lib-json' : [files('lib/test_json.cpp'), [libppd_dep, gtest_dep]],
  'lib-frame-clock' : [files('lib/test_frame_clock.cpp'), [libppd_dep, gtest_dep]],
  'lib-sim' : [files('lib/test_sim.cpp'), [libppd_dep, gtest_dep]],
  'lib-planar' : [files('lib/test_planar.cpp'), [libppd_dep, gtest_dep]],
  'lib-odometry' : [files('lib/test_odometry.cpp'), [libppd_dep, gtest_dep]],
  'lib-road-view' : [files('lib/test_road_view.cpp'), [libppd_dep, gtest_dep]],
  'lib-self-calibration' : [files('lib/test_self_calibration.cpp'), [libppd_dep, gtest_dep]],
  'lib-scene-cut' : [files('lib/test_scene_cut.cpp'), [libppd_dep, gtest_dep]],
  'lib-detect' : [files('lib/test_detect.cpp'), [libppd_dep, gtest_dep]],
  'lib-track' : [files('lib/test_track.cpp'), [libppd_dep, gtest_dep]],
  'lib-inpainting' : [files('lib/test_inpainting.cpp'), [libppd_dep, gtest_dep]],
  'lib-events' : [files('lib/test_events.cpp'), [libppd_dep, gtest_dep]],
  'lib-diary' : [files('lib/test_diary.cpp'), [libppd_diary_dep, gtest_dep]],
  'lib-diary-writer' : [files('lib/test_diary_writer.cpp'), [libppd_diary_dep, gtest_dep]],
  'lib-drive-recorder' : [files('lib/test_drive_recorder.cpp'), [libppd_diary_dep, gtest_dep]],
  'lib-overlay' : [files('lib/test_overlay.cpp'), [libppd_dep, gtest_dep]],
  'tool-eval-real' : [files('tools/test_eval_real.cpp'), [libppd_dep, gtest_dep]],
}
gst_tests = {
  'meta-json' : files('metadata/test_meta_json.cpp'),
  'meta-side-channels' : files('metadata/test_side_channels.cpp'),
  'meta-pipeline' : files('elements/test_meta_pipeline.cpp'),
  'element-metadump' : files('elements/test_metadump.cpp'),
  'element-simsrc' : files('elements/test_simsrc.cpp'),
  'element-odometry' : files('elements/test_odometry.cpp'),
  'element-scene-cut' : files('elements/test_scene_cut.cpp'),
  'element-detect' : files('elements/test_detect.cpp'),
  'element-events' : files('elements/test_events.cpp'),
  'element-track' : files('elements/test_track.cpp'),
  'element-diarysink' : files('elements/test_diarysink.cpp'),
  'element-event-clips' : files('elements/test_event_clips.cpp'),
  'element-overlay' : files('elements/test_overlay.cpp'),
  'element-bin' : files('elements/test_bin.cpp'),
  'element-src' : files('elements/test_src.cpp'),
  'element-bad-input' : files('elements/test_bad_input.cpp'),
}

if mosquitto_dep.found()
  unit_tests += {'lib-fleet' : [files('lib/test_fleet.cpp'), [libppd_fleet_dep, glib_dep, gtest_dep]]}
endif
if libpq_dep.found()
  # The diary on a real PostgreSQL server (Debian's postgresql, started by the test).
  # Also ppd-diary's commands and the viewer's API on both backends.
  test('lib-diary-postgres',
    executable('test-lib-diary-postgres', 'lib/test_diary_postgres.cpp', '../tools/serve/api.cpp',
      '../tools/serve/clip_files.cpp', '../tools/serve/access.cpp', '../tools/serve/http_range.cpp',
      include_directories : include_directories('../tools', 'support'),
      dependencies : [libppd_diary_dep, glib_dep, gtest_dep]),
    env : test_env, protocol : 'gtest', timeout : 300, depends : [ppd_diary_exe])
endif

foreach name, t : unit_tests
  exe = executable('test-' + name, t[0], dependencies : t[1],
    include_directories : include_directories('support'))
  test(name, exe, env : test_env, protocol : 'gtest', timeout : 300)
endforeach

gst_test_deps = [gtest_nomain, gst_dep, gstbase_dep, gstvideo_dep, gstapp_dep, gstcheck_dep, ppdmeta_dep, libppd_dep,
                 libppd_diary_dep]
if mosquitto_dep.found()
  # ppdmqtt against a real broker (Debian's mosquitto, started by the test).
  gst_tests += {'element-mqtt' : files('elements/test_mqtt.cpp')}
  gst_test_deps += mosquitto_dep
  if libpq_dep.found()
    # Issue 28's acceptance: four rendered drives into one PostgreSQL and one
    # broker, each stopped for 20 s mid-drive.
    gst_tests += {'element-fleet' : files('elements/test_fleet.cpp')}
    gst_test_deps += libpq_dep
  endif
endif

foreach name, src : gst_tests
  exe = executable('test-' + name, src,
    include_directories : include_directories('support'),
    link_with : gst_test_main,
    dependencies : gst_test_deps)
  test(name, exe, env : test_env, protocol : 'gtest', timeout : 300,
    depends : [gstppd, ppd_train_exe, ppd_diary_exe, ppd_eval_diary_exe])
endforeach

# The GI test needs Debian's python3-gi, which a separately built python3 on
# the PATH may not see: use the system interpreter.
system_python = find_program('/usr/bin/python3', required : false)
if system_python.found() and ppdmeta_gir.length() > 0
  env = test_env
  env.set('GI_TYPELIB_PATH', meson.project_build_root() / 'metadata')
  env.prepend('LD_LIBRARY_PATH', meson.project_build_root() / 'metadata')
  if get_option('b_sanitize') != 'none'
    # An instrumented library in an uninstrumented interpreter needs the
    # sanitizer runtime loaded first; Python's own allocations are not ours.
    env.set('LD_PRELOAD', sanitizer_preload)
    env.set('ASAN_OPTIONS', 'detect_leaks=0:abort_on_error=1')
  endif
  test('python-gi-metas', system_python,
    args : [files('python/test_gi_metas.py')],
    env : env, timeout : 300, depends : [ppdmeta_gir[1], gstppd])
endif

# ppd-diary serve over real HTTP (raw sockets): binding, the page, the API,
# clips with Range, and every way out of the clip folder.
test('tool-diary-serve',
  executable('test-tool-diary-serve', 'tools/test_diary_serve.cpp', '../tools/serve/clip_files.cpp',
    '../tools/serve/access.cpp', '../tools/serve/http_range.cpp',
    include_directories : include_directories('../tools', 'support'), dependencies : [libppd_diary_dep, glib_dep, gtest_dep]),
  env : test_env, protocol : 'gtest', timeout : 120, depends : [ppd_diary_exe])

# ppd-record as a child process: SIGINT mid-drive into a valid diary with
# playable clips; sources that are missing or not video.
record_env = test_env
record_env.set('PPD_RECORD', ppd_record_exe.full_path())
test('tool-record',
  executable('test-tool-record', 'tools/test_record.cpp',
    include_directories : include_directories('support'),
    link_with : gst_test_main,
    dependencies : [gtest_nomain, gst_dep, libppd_dep, libppd_diary_dep]),
  env : record_env, protocol : 'gtest', timeout : 600, depends : [gstppd, ppd_record_exe])
test('tool-faults',
  executable('test-tool-faults', 'tools/test_faults.cpp', include_directories : include_directories('support'),
    link_with : gst_test_main, dependencies : [gtest_nomain, gst_dep, ppdmeta_dep, libppd_dep, libppd_diary_dep]),
  env : record_env, protocol : 'gtest', timeout : 900, depends : [gstppd, ppd_record_exe])

# The viewer in headless Chromium, driven by playwright-core from npm
# (tests/browser/package-lock.json), installed into the build folder.
viewer_diary_exe = executable('ppd-test-viewer-diary', 'browser/make_viewer_diary.cpp',
  dependencies : [libppd_diary_dep, gst_dep])
browser_env = test_env
browser_env.set('PPD_VIEWER_DIARY', viewer_diary_exe.full_path())
browser_env.set('PPD_BROWSER_DEPS', meson.current_build_dir() / 'browser-node')
browser_env.set('PPD_TEST_LOG_DIR', meson.project_build_root() / 'meson-logs')
test('browser-viewer', find_program('bash'),
  args : [files('browser/run-browser-test.sh')],
  env : browser_env, timeout : 300, depends : [ppd_diary_exe, ppd_train_exe, viewer_diary_exe])
