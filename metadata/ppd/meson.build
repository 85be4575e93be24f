ppdmeta_enums = gnome.mkenums_simple('ppdmeta-enumtypes',
  sources : files('ppdmetatypes.h'),
  header_prefix : '#include <ppd/ppdmetatypes.h>',
  install_header : true,
  install_dir : get_option('includedir') / 'gstreamer-1.0' / 'ppd')
ppdmeta_enum_c = ppdmeta_enums[0]
ppdmeta_enum_h = ppdmeta_enums[1]
