# libppd: the algorithms, plain C++ over OpenCV and Eigen. No GStreamer or GLib here.
libppd_sources = files(
  'camera.cpp',
  'vocabulary.cpp',
  'frame_clock.cpp',
  'json.cpp',
  'sim/scenario.cpp',
  'sim/world.cpp',
  'sim/labels.cpp',
  'sim/renderer.cpp',
  'sim/drive.cpp',
  'sim/ground_truth.cpp',
  'odometry/planar.cpp',
  'odometry/features.cpp',
  'odometry/static_mask.cpp',
  'odometry/road_shift.cpp',
  'odometry/self_calibration.cpp',
  'odometry/visual_odometry.cpp',
  'odometry/kitti.cpp',
  'odometry/motion_filter.cpp',
  'odometry/scene_cut.cpp',
  'odometry/ego_motion.cpp',
  'odometry/trajectory_metrics.cpp',
  'detect/detection.cpp',
  'detect/dnn_detector.cpp',
  'detect/detection_worker.cpp',
  'detect/ground_constraint.cpp',
  'detect/hog_detector.cpp',
  'detect/hog_features.cpp',
  'detect/crop_dataset.cpp',
  'detect/evaluation.cpp',
  'detect/road_user_detector.cpp',
  'track/assignment.cpp',
  'track/mot_format.cpp',
  'track/mot_metrics.cpp',
  'track/box_filter.cpp',
  'track/multi_object_tracker.cpp',
  'track/mot_sequence.cpp',
  'detect/inpainting_verifier.cpp',
  'events/interval.cpp',
  'events/subevents.cpp',
  'events/str_tree.cpp',
  'events/recogniser.cpp',
  'events/definitions.cpp',
  'events/sim_input.cpp',
  'events/evaluation.cpp',
  'events/trajectories.cpp',
  'track/ground_ekf.cpp',
  'track/visual_trackers.cpp',
  'track/road_user_tracker.cpp',
  'track/flatness.cpp',
  'overlay/scene.cpp',
  'overlay/raster.cpp',
)

libppd_deps = [opencv_dep, eigen_dep, dependency('threads')]

libppd = static_library('ppd', libppd_sources,
  include_directories : include_directories('.'),
  dependencies : libppd_deps,
  # The plugin is a shared module, so this code must be position independent.
  pic : true)

libppd_dep = declare_dependency(link_with : libppd,
  include_directories : include_directories('.'),
  dependencies : libppd_deps)

# libppd-diary: the diary's storage (SQLite, and PostgreSQL over libpq when
# it is there), queries and exports (docs/diary.md, docs/fleet.md). Apart
# from libppd so that only the diary's users link SQLite and libpq.
sqlite_dep = dependency('sqlite3', version : '>= 3.35')  # RETURNING, sqlite_schema
libpq_dep = dependency('libpq', required : false)
libppd_diary_sources = files('diary/diary.cpp', 'diary/sqlite_backend.cpp', 'diary/export.cpp',
  'diary/import.cpp', 'diary/writer.cpp', 'diary/recorder.cpp')
libppd_diary_deps = [sqlite_dep, libppd_dep]
if libpq_dep.found()
  libppd_diary_sources += files('diary/postgres_backend.cpp')
  libppd_diary_deps += libpq_dep
else
  # A postgresql:// location is then a DiaryError that says so.
  libppd_diary_sources += files('diary/postgres_absent.cpp')
  warning('libpq not found (Debian: libpq-dev): no PostgreSQL diary')
endif
libppd_diary = static_library('ppd-diary', libppd_diary_sources,
  include_directories : include_directories('.'),
  dependencies : libppd_diary_deps,
  pic : true)

libppd_diary_dep = declare_dependency(link_with : libppd_diary,
  include_directories : include_directories('.'),
  dependencies : libppd_diary_deps)

# libppd-fleet: a car's outbox and its MQTT publisher (docs/fleet.md), over
# libmosquitto; apart so that only ppdmqtt and its tests link it.
mosquitto_dep = dependency('libmosquitto', required : false)
if mosquitto_dep.found()
  libppd_fleet = static_library('ppd-fleet', files('fleet/outbox.cpp', 'fleet/mqtt_publisher.cpp'),
    include_directories : include_directories('.'),
    dependencies : [mosquitto_dep, libppd_dep],
    pic : true)
  libppd_fleet_dep = declare_dependency(link_with : libppd_fleet,
    include_directories : include_directories('.'),
    dependencies : [mosquitto_dep, libppd_dep])
else
  warning('libmosquitto not found (Debian: libmosquitto-dev): no ppdmqtt element')
endif
