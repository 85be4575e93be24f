project('ppd', 'c', 'cpp',
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 1.0.0',
  default_options : [
    'c_std=c11',
    'cpp_std=c++17',
    'warning_level=2',
    'buildtype=debugoptimized',
    # Where Debian's GStreamer looks for plugins, so that `meson install`
    # makes the elements usable without GST_PLUGIN_PATH.
    'prefix=/usr',
  ])

gst_api_version = '1.0'
gst_req = '>= 1.22.0'

cc = meson.get_compiler('c')
cxx = meson.get_compiler('cpp')

# GObject boilerplate casts function pointers and leaves some parameters
# unused by design; these warnings say nothing about our code there.
add_project_arguments(cc.get_supported_arguments(['-Wno-unused-parameter',
    '-Wno-missing-field-initializers', '-Wno-cast-function-type']),
  language : 'c')
add_project_arguments(cxx.get_supported_arguments(['-Wno-unused-parameter',
    '-Wno-missing-field-initializers', '-Wno-cast-function-type']),
  language : 'cpp')

glib_dep = dependency('glib-2.0', version : '>= 2.74')
gobject_dep = dependency('gobject-2.0')
gst_dep = dependency('gstreamer-' + gst_api_version, version : gst_req)
gstbase_dep = dependency('gstreamer-base-' + gst_api_version, version : gst_req)
gstvideo_dep = dependency('gstreamer-video-' + gst_api_version, version : gst_req)
gstapp_dep = dependency('gstreamer-app-' + gst_api_version, version : gst_req)
gstcheck_dep = dependency('gstreamer-check-' + gst_api_version, version : gst_req)
json_dep = dependency('json-glib-1.0', version : '>= 1.6')
opencv_dep = dependency('opencv4', version : '>= 4.6')
eigen_dep = dependency('eigen3', version : '>= 3.4')
gtest_dep = dependency('gtest', main : true)

plugins_install_dir = get_option('libdir') / 'gstreamer-' + gst_api_version

subdir('lib')
subdir('metadata')
subdir('plugins')
subdir('tools')
subdir('tests')
subdir('fuzz')

install_subdir('scenarios', install_dir : get_option('datadir') / 'ppd')
install_data('models/vehicle-hog-svm.yaml', 'models/events-default.json',
  install_dir : get_option('datadir') / 'ppd' / 'models')
