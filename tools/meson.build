# Command-line tools.
executable('ppd-sim', 'ppd-sim.cpp',
  dependencies : [gst_dep],
  install : true)

executable('ppd-bench-render', 'ppd-bench-render.cpp',
  cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"'],
  dependencies : [libppd_dep])

executable('ppd-eval-odometry', 'ppd-eval-odometry.cpp',
  dependencies : [libppd_dep],
  install : true)

executable('ppd-kitti-vo', 'ppd-kitti-vo.cpp',
  dependencies : [libppd_dep],
  install : true)

executable('ppd-calibrate-ground', 'ppd-calibrate-ground.cpp',
  dependencies : [libppd_dep],
  install : true)

executable('ppd-train-detector', 'ppd-train-detector.cpp',
  dependencies : [libppd_dep],
  install : true)

executable('ppd-bench-detect', 'ppd-bench-detect.cpp',
  cpp_args : ['-DPPD_SOURCE_ROOT="' + meson.project_source_root() + '"'],
  dependencies : [libppd_dep])

executable('ppd-eval-detection', 'ppd-eval-detection.cpp',
  cpp_args : ['-DPPD_SOURCE_ROOT="' + meson.project_source_root() + '"'],
  dependencies : [libppd_dep],
  install : true)

executable('ppd-eval-mot', 'ppd-eval-mot.cpp',
  dependencies : [libppd_dep],
  install : true)

executable('ppd-bench-track', 'ppd-bench-track.cpp',
  dependencies : [libppd_dep])

executable('ppd-eval-inpainting', 'ppd-eval-inpainting.cpp',
  cpp_args : ['-DPPD_SOURCE_ROOT="' + meson.project_source_root() + '"'],
  dependencies : [libppd_dep])

executable('ppd-eval-events', 'ppd-eval-events.cpp',
  cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"',
              '-DPPD_MODEL_SOURCE_DIR="' + meson.project_source_root() / 'models' + '"'],
  dependencies : [libppd_dep],
  install : true)

ppd_train_exe = executable('ppd-train', 'ppd-train.cpp',
  cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"',
              '-DPPD_SCENARIO_INSTALL_DIR="' + get_option('prefix') / get_option('datadir') / 'ppd' / 'scenarios' + '"',
              '-DPPD_MODEL_SOURCE_DIR="' + meson.project_source_root() / 'models' + '"',
              '-DPPD_MODEL_INSTALL_DIR="' + get_option('prefix') / get_option('datadir') / 'ppd' / 'models' + '"'],
  dependencies : [libppd_dep],
  install : true)

executable('ppd-bench-events', 'ppd-bench-events.cpp',
  cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"',
              '-DPPD_MODEL_SOURCE_DIR="' + meson.project_source_root() / 'models' + '"'],
  dependencies : [libppd_dep])

executable('ppd-eval-visual', 'ppd-eval-visual.cpp',
  cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"'],
  dependencies : [libppd_dep])

# ppd-diary serve: libsoup 3 for HTTP, and the viewer's page compiled in
# with GResource, so the installed command needs no files beside it.
soup_dep = dependency('libsoup-3.0', version : '>= 3.0')
gio_dep = dependency('gio-2.0')
gnome = import('gnome')
viewer_resources = gnome.compile_resources('viewer-resources', 'viewer/viewer.gresource.xml',
  source_dir : 'viewer', c_name : 'ppd_viewer')
ppd_serve_sources = files('serve/server.cpp', 'serve/api.cpp', 'serve/clip_files.cpp', 'serve/access.cpp',
  'serve/http_range.cpp')

ppd_diary_exe = executable('ppd-diary', 'ppd-diary.cpp', ppd_serve_sources, viewer_resources,
  dependencies : [libppd_diary_dep, soup_dep, gio_dep],
  install : true)
# A recorded diary against the simulator's ground truth: events, clips, summary.
ppd_eval_diary_exe = executable('ppd-eval-diary', 'ppd-eval-diary.cpp',
  dependencies : [libppd_diary_dep, gst_dep],
  install : true)
# Memory of ppdeventclips over a long drive, run fast (not a unit test: minutes).
executable('ppd-soak-clips', 'ppd-soak-clips.cpp',
  dependencies : [gst_dep, ppdmeta_dep])
# The recorder: any file, URI, V4L2 camera or KITTI sequence through the
# whole chain into the diary, stopped cleanly by Ctrl-C (docs/pipelines.md).
ppd_record_exe = executable('ppd-record', 'ppd-record.cpp',
  dependencies : [gst_dep, ppdmeta_dep, libppd_dep],
  install : true)
# ppdoverlay's cost per frame and format, CPU time of one thread (docs/overlay.md).
executable('ppd-bench-overlay', 'ppd-bench-overlay.cpp',
  cpp_args : ['-DPPD_PLUGIN_BUILD_DIR="' + plugins_build_dir + '"'],
  dependencies : [gst_dep, gstvideo_dep, gstcheck_dep, ppdmeta_dep])
# The end-to-end benchmark (issue 10): fps of decoding alone and of each
# element added in turn, CPU per element, peak memory (bench/pipeline.sh).
executable('ppd-bench-pipeline', 'ppd-bench-pipeline.cpp',
  cpp_args : ['-DPPD_PLUGIN_BUILD_DIR="' + plugins_build_dir + '"'],
  dependencies : [gst_dep])

executable('ppd-vo-trace', 'ppd-vo-trace.cpp',
  dependencies : [libppd_dep, opencv_dep])

# tools/eval-real.sh's scorer: ppd-record runs on the real clips against
# their hand labels (tests/data/real-footage.json, docs/real-footage.md).
ppd_eval_real_exe = executable('ppd-eval-real', 'ppd-eval-real.cpp',
  dependencies : [libppd_dep, libppd_diary_dep])

# Cars publishing to one MQTT broker that goes away mid-drive (docs/fleet.md).
if mosquitto_dep.found()
  executable('ppd-bench-fleet', 'ppd-bench-fleet.cpp',
    cpp_args : ['-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"'],
    include_directories : include_directories('../tests/support'),
    dependencies : [gst_dep, gstapp_dep, ppdmeta_dep, libppd_dep, libppd_diary_dep, mosquitto_dep, glib_dep])
endif
