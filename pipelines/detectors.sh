# shellcheck shell=bash
# The detectors as ppd's scripts run them, in one place (sourced, with ROOT
# set to the checkout). tools/ppd-record.cpp applies the same defaults
# itself when it is not told (its --detect-interval, --detect-max-interval).
#
# YOLOX-nano: the model from the shared data, on a thread of its own
# (interval=0; at least every second frame, ppddetect's max-interval
# default), at 320x320, and with a core left to the streaming thread.
# 320 and threads=0 are chosen in docs/detection.md ("Choosing the
# network") and docs/pipelines.md ("YOLOX at 320"); threads=0 goes with a
# detector that keeps up, so a caller asking for 416 should also ask for
# threads=-1. PPD_MODEL overrides the model.
PPD_YOLOX_MODEL=${PPD_MODEL:-${PPD_SHARED_DATA:-$ROOT/../shared/data}/models/yolox-nano/yolox_nano.onnx}
PPD_YOLOX_INPUT_SIZE=320
PPD_YOLOX_THREADS=0
# ppdtrack's births: YOLOX scores rendered and real cars 0.3-0.6, below the
# 0.5 made for HOG's scale (docs/tracking.md).
PPD_YOLOX_BIRTH_SCORE=0.3
# HOG (people and the trained vehicle model): on a thread of its own too,
# at least every second frame. It keeps up with most frames, the chain runs
# at twice real time at 1280x720, and tracks are as good or better than on
# every frame (docs/pipelines.md, "HOG at 60 fps").
PPD_HOG_INTERVAL=0
PPD_HOG_MAX_INTERVAL=2
