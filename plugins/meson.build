# libgstppd: one plugin, every ppd element; each a thin adapter over lib/.
gstppd_sources = files(
  'plugin.cpp',
  'gstppdmetadump.cpp',
)

gstppd = library('gstppd', gstppd_sources,
  cpp_args : ['-DPPD_VERSION="' + meson.project_version() + '"',
              '-DPACKAGE="ppd"',
              '-DGST_USE_UNSTABLE_API'],
  dependencies : [gst_dep, gstbase_dep, gstvideo_dep, ppdmeta_dep, libppd_dep],
  install : true,
  install_dir : plugins_install_dir)

plugins_build_dir = meson.current_build_dir()
