# libgstppd: one plugin, every ppd element; each a thin adapter over lib/.
gstppd_sources = files(
  'plugin.cpp',
  'gstppdmetadump.cpp',
  'gstppdsimsrc.cpp',
  'gstppdodometry.cpp',
  'gstppddetect.cpp',
  'gstppdevents.cpp',
  'gstppdtrack.cpp',
  'gstppddiarysink.cpp',
  'ppddiaryclips.cpp',
  'ppddiarymeta.cpp',
  'ppdlibmeta.cpp',
  'ppddiarynotices.cpp',
  'gstppdeventclips.cpp',
  'ppdcliprecorder.cpp',
  'ppdframe.cpp',
  'ppdcaps.cpp',
  'ppdclock.cpp',
  'ppdbundled.cpp',
  'ppdproperties.cpp',
  'gstppdoverlay.cpp',
  'gstppdbin.cpp',
  'gstppdsrc.cpp',
)

gstppd_deps = [gst_dep, gstbase_dep, gstvideo_dep, gstapp_dep, ppdmeta_dep, libppd_dep, libppd_diary_dep]
gstppd_args = []
if mosquitto_dep.found()
  gstppd_sources += files('gstppdmqtt.cpp')
  gstppd_deps += libppd_fleet_dep
  gstppd_args += '-DPPD_HAVE_MQTT'
endif

gstppd = library('gstppd', gstppd_sources,
  cpp_args : ['-DPPD_VERSION="' + meson.project_version() + '"',
              '-DPACKAGE="ppd"',
              '-DPPD_SCENARIO_SOURCE_DIR="' + meson.project_source_root() / 'scenarios' + '"',
              '-DPPD_SCENARIO_INSTALL_DIR="' + get_option('prefix') / get_option('datadir') / 'ppd' / 'scenarios' + '"',
              '-DPPD_MODEL_SOURCE_DIR="' + meson.project_source_root() / 'models' + '"',
              '-DPPD_MODEL_INSTALL_DIR="' + get_option('prefix') / get_option('datadir') / 'ppd' / 'models' + '"',
              '-DGST_USE_UNSTABLE_API'] + gstppd_args,
  dependencies : gstppd_deps,
  install : true,
  install_dir : plugins_install_dir)

plugins_build_dir = meson.current_build_dir()
