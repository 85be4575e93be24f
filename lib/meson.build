# libppd: the algorithms, plain C++ over OpenCV and Eigen. No GStreamer or GLib here.
libppd_sources = files(
  'ppd/camera.cpp',
  'ppd/vocabulary.cpp',
  'ppd/frame_clock.cpp',
  'ppd/json.cpp',
  'ppd/file.cpp',
  'ppd/sim/scenario.cpp',
  'ppd/sim/world.cpp',
  'ppd/sim/labels.cpp',
  'ppd/sim/renderer.cpp',
  'ppd/sim/drive.cpp',
  'ppd/sim/ground_truth.cpp',
  'ppd/odometry/planar.cpp',
  'ppd/odometry/features.cpp',
  'ppd/odometry/static_mask.cpp',
  'ppd/odometry/road_shift.cpp',
  'ppd/odometry/self_calibration.cpp',
  'ppd/odometry/visual_odometry.cpp',
  'ppd/odometry/kitti.cpp',
  'ppd/odometry/motion_filter.cpp',
  'ppd/odometry/scene_cut.cpp',
  'ppd/odometry/ego_motion.cpp',
  'ppd/odometry/trajectory_metrics.cpp',
  'ppd/detect/detection.cpp',
  'ppd/detect/dnn_detector.cpp',
  'ppd/detect/detection_worker.cpp',
  'ppd/detect/ground_constraint.cpp',
  'ppd/detect/hog_detector.cpp',
  'ppd/detect/hog_features.cpp',
  'ppd/detect/crop_dataset.cpp',
  'ppd/detect/evaluation.cpp',
  'ppd/detect/road_user_detector.cpp',
  'ppd/track/assignment.cpp',
  'ppd/track/mot_format.cpp',
  'ppd/track/mot_metrics.cpp',
  'ppd/track/box_filter.cpp',
  'ppd/track/multi_object_tracker.cpp',
  'ppd/track/mot_sequence.cpp',
  'ppd/detect/inpainting_verifier.cpp',
  'ppd/events/interval.cpp',
  'ppd/events/subevents.cpp',
  'ppd/events/str_tree.cpp',
  'ppd/events/recogniser.cpp',
  'ppd/events/definitions.cpp',
  'ppd/eval/sim_input.cpp',
  'ppd/events/evaluation.cpp',
  'ppd/events/trajectories.cpp',
  'ppd/track/ground_ekf.cpp',
  'ppd/track/visual_trackers.cpp',
  'ppd/track/road_user_tracker.cpp',
  'ppd/track/flatness.cpp',
  'ppd/overlay/scene.cpp',
  'ppd/overlay/raster.cpp',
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
libppd_diary_sources = files('ppd/diary/diary.cpp', 'ppd/diary/sqlite_backend.cpp', 'ppd/diary/export.cpp', 'ppd/diary/event_json.cpp',
  'ppd/diary/import.cpp', 'ppd/diary/writer.cpp', 'ppd/diary/recorder.cpp')
libppd_diary_deps = [sqlite_dep, libppd_dep]
if libpq_dep.found()
  libppd_diary_sources += files('ppd/diary/postgres_backend.cpp')
  libppd_diary_deps += libpq_dep
else
  # A postgresql:// location is then a DiaryError that says so.
  libppd_diary_sources += files('ppd/diary/postgres_absent.cpp')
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
  libppd_fleet = static_library('ppd-fleet', files('ppd/fleet/outbox.cpp', 'ppd/fleet/mqtt_publisher.cpp'),
    include_directories : include_directories('.'),
    dependencies : [mosquitto_dep, libppd_dep],
    pic : true)
  libppd_fleet_dep = declare_dependency(link_with : libppd_fleet,
    include_directories : include_directories('.'),
    dependencies : [mosquitto_dep, libppd_dep])
else
  warning('libmosquitto not found (Debian: libmosquitto-dev): no ppdmqtt element')
endif
