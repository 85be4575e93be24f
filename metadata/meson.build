# libgstppdmeta-1.0: the GstMetas the ppd elements attach, for applications.
ppdmeta_headers = files(
  'ppd/ppdmeta.h',
  'ppd/ppdmetatypes.h',
  'ppd/ppdegomotionmeta.h',
  'ppd/ppdobjectsmeta.h',
  'ppd/ppdtracksmeta.h',
  'ppd/ppdeventmeta.h',
  'ppd/ppdmetajson.h',
  'ppd/ppdgap.h',
  'ppd/ppdclip.h',
)
ppdmeta_sources = files(
  'ppdmetacommon.c',
  'ppdegomotionmeta.c',
  'ppdobjectsmeta.c',
  'ppdtracksmeta.c',
  'ppdeventmeta.c',
  'ppdmetajson.c',
  'ppdgap.c',
  'ppdclip.c',
)

gnome = import('gnome')
# Generates ppd/ppdmeta-enumtypes.{c,h} in the build tree, so that
# <ppd/ppdmeta-enumtypes.h> resolves like the other headers.
subdir('ppd')

ppdmeta_inc = include_directories('.')

libm = cc.find_library('m', required : false)
ppdmeta_deps = [gst_dep, gstvideo_dep, json_dep, libm]

libgstppdmeta = shared_library('gstppdmeta-' + gst_api_version,
  ppdmeta_sources, ppdmeta_enum_c, ppdmeta_enum_h,
  # The generated enum source includes its header's neighbours by bare name.
  include_directories : [ppdmeta_inc, include_directories('ppd')],
  c_args : ['-DG_LOG_DOMAIN="ppdmeta"'],
  dependencies : ppdmeta_deps,
  version : '0.1.0',
  soversion : '0',
  install : true)

install_headers(ppdmeta_headers, 'ppd/ppdmeta.hpp',
  subdir : 'gstreamer-1.0' / 'ppd')

pkg = import('pkgconfig')
pkg.generate(libgstppdmeta,
  name : 'gstppdmeta-1.0',
  description : 'Metadata of the ppd personal driving diary GStreamer elements',
  subdirs : 'gstreamer-1.0',
  requires : ['gstreamer-1.0', 'gstreamer-video-1.0'])

ppdmeta_gir = []
gir_dep = dependency('gobject-introspection-1.0', required : get_option('introspection'))
if gir_dep.found()
  ppdmeta_gir = gnome.generate_gir(libgstppdmeta,
    sources : ppdmeta_headers + ppdmeta_sources + [ppdmeta_enum_h, ppdmeta_enum_c],
    namespace : 'Ppd',
    nsversion : '1.0',
    identifier_prefix : 'Ppd',
    symbol_prefix : 'ppd',
    includes : ['Gst-1.0', 'GstVideo-1.0'],
    header : 'ppd/ppdmeta.h',
    export_packages : 'gstppdmeta-1.0',
    # The scanner calls every *_get_type(), and registering a meta API needs
    # an initialised GStreamer (as in GStreamer's own builds).
    extra_args : ['--quiet',
      '--add-init-section=extern void gst_init(gint*,gchar**);' +
      'g_setenv("GST_REGISTRY_1.0", "/no/such/registry.bin", TRUE);' +
      'g_setenv("GST_PLUGIN_PATH_1_0", "", TRUE);' +
      'g_setenv("GST_PLUGIN_SYSTEM_PATH_1_0", "", TRUE);' +
      'gst_init(NULL,NULL);'],
    install : true)
endif

ppdmeta_dep = declare_dependency(link_with : libgstppdmeta,
  include_directories : ppdmeta_inc,
  sources : [ppdmeta_enum_h],
  dependencies : [gst_dep, gstvideo_dep])
