#!/usr/bin/python3
"""Python reads every ppd meta through GObject-Introspection, in a pad probe.

Buffers get their metas from Python through the Ppd typelib, go through a real
colour conversion and a 2x downscale, and a probe on the sink reads them back.
"""
import sys
import unittest

import gi

gi.require_version("Gst", "1.0")
gi.require_version("Ppd", "1.0")
from gi.repository import GLib, Gst, Ppd  # noqa: E402

Gst.init(None)

N_BUFFERS = 4


def add_metas(buf, i):
    ego = Ppd.buffer_add_ego_motion_meta(buf)
    ego.valid = True
    ego.speed = 12.5 + i
    ego.z = 100.0 * i
    ego.inliers = 300 + i
    ego.set_homography([1.0, 0, 0, 0, 1.0, 0, 0, 0.001, 0.5], 320, 240)

    objects = Ppd.buffer_add_objects_meta(buf)
    for k in range(2):
        o = Ppd.Object()
        o.id = k
        o.object_class = Ppd.ObjectClass.VEHICLE
        o.vehicle_type = Ppd.VehicleType.BUS
        o.x, o.y, o.w, o.h = 40 + 20 * k, 100, 60, 40
        o.score = 0.75
        o.has_ground = True
        o.ground_x, o.ground_z = -1.5, 20.0 + k
        o.set_detector_name("hog-svm")
        objects.add_object(o)

    tracks = Ppd.buffer_add_tracks_meta(buf)
    t = Ppd.Track()
    t.init()
    t.id = 4242
    t.object_class = Ppd.ObjectClass.PEDESTRIAN
    t.state = Ppd.TrackState.CONFIRMED
    t.x, t.y, t.w, t.h = 200, 60, 20, 50
    t.world_z = 55.5
    t.ego_vz = -3.25
    tracks.add_track(t)

    events = Ppd.buffer_add_event_meta(buf)
    e = Ppd.Event()
    e.init()
    e.id = 9
    e.set_event_type_name("sudden-stop")
    e.start_running_time = 2 * Gst.SECOND
    e.end_running_time = 5 * Gst.SECOND
    e.confidence = 0.9
    e.cause = Ppd.ObjectClass.PEDESTRIAN
    e.stop_distance = 7.5
    e.add_actor(4242)
    events.add_event(e)


class GiMetaTest(unittest.TestCase):
    def test_every_meta_is_readable_in_a_probe(self):
        pipeline = Gst.parse_launch(
            "appsrc name=src format=time caps=video/x-raw,format=I420,width=320,height=240,"
            "framerate=10/1 ! videoconvert ! video/x-raw,format=RGBA ! videoscale "
            "! video/x-raw,width=160,height=120 ! fakesink name=sink")
        seen = []

        def probe(pad, info):
            buf = info.get_buffer()
            ego = Ppd.buffer_get_ego_motion_meta(buf)
            objects = Ppd.buffer_get_objects_meta(buf)
            tracks = Ppd.buffer_get_tracks_meta(buf)
            events = Ppd.buffer_get_event_meta(buf)
            record = {"ego": None}
            if ego is not None:
                h = ego.get_homography()
                record["ego"] = (ego.valid, ego.speed, ego.z, ego.inliers, h is not None, list(h),
                                 ego.homography_width)
                record["ground"] = ego.image_to_ground(80, 100, 160, 120)
            record["objects"] = []
            for k in range(objects.get_n_objects()):
                o = objects.get_object(k)
                record["objects"].append((o.id, o.object_class, o.vehicle_type, o.x, o.y, o.w,
                                          o.h, round(o.score, 4), o.ground_z,
                                          o.get_detector_name()))
            record["tracks"] = []
            for k in range(tracks.get_n_tracks()):
                t = tracks.get_track(k)
                record["tracks"].append((t.id, t.object_class, t.state, t.x, t.w, t.world_z,
                                         t.ego_vz, t.first_seen))
            record["events"] = []
            for k in range(events.get_n_events()):
                e = events.get_event(k)
                record["events"].append((e.id, e.get_event_type_name(),
                                         e.start_running_time, e.end_running_time, e.cause,
                                         e.stop_distance, e.n_actors, e.get_actor(0)))
            record["json"] = Ppd.buffer_metas_to_json(buf)
            seen.append(record)
            return Gst.PadProbeReturn.OK

        sink = pipeline.get_by_name("sink")
        sink.get_static_pad("sink").add_probe(Gst.PadProbeType.BUFFER, probe)
        src = pipeline.get_by_name("src")
        pipeline.set_state(Gst.State.PLAYING)
        for i in range(N_BUFFERS):
            buf = Gst.Buffer.new_allocate(None, 320 * 240 * 3 // 2, None)
            buf.pts = i * Gst.SECOND // 10
            buf.duration = Gst.SECOND // 10
            add_metas(buf, i)
            self.assertEqual(src.emit("push-buffer", buf), Gst.FlowReturn.OK)
        src.emit("end-of-stream")
        msg = pipeline.get_bus().timed_pop_filtered(
            30 * Gst.SECOND, Gst.MessageType.EOS | Gst.MessageType.ERROR)
        pipeline.set_state(Gst.State.NULL)
        self.assertIsNotNone(msg)
        self.assertEqual(msg.type, Gst.MessageType.EOS, msg.parse_error() if msg.type ==
                         Gst.MessageType.ERROR else "")

        self.assertEqual(len(seen), N_BUFFERS)
        for i, r in enumerate(seen):
            valid, speed, z, inliers, ok, h, hw = r["ego"]
            self.assertTrue(valid)
            self.assertAlmostEqual(speed, 12.5 + i)
            self.assertAlmostEqual(z, 100.0 * i)
            self.assertEqual(inliers, 300 + i)
            self.assertTrue(ok)
            self.assertEqual(h, [1.0, 0, 0, 0, 1.0, 0, 0, 0.001, 0.5])
            self.assertEqual(hw, 320)
            # (80, 100) at 160x120 is (160, 200) at 320x240: w = 0.2 + 0.5.
            ok, gx, gz = r["ground"]
            self.assertTrue(ok)
            self.assertAlmostEqual(gx, 160 / 0.7)
            self.assertAlmostEqual(gz, 200 / 0.7)
            # Boxes halved by the downscale; everything else as written.
            self.assertEqual(r["objects"], [
                (0, Ppd.ObjectClass.VEHICLE, Ppd.VehicleType.BUS, 20, 50, 30, 20, 0.75, 20.0,
                 "hog-svm"),
                (1, Ppd.ObjectClass.VEHICLE, Ppd.VehicleType.BUS, 30, 50, 30, 20, 0.75, 21.0,
                 "hog-svm")])
            self.assertEqual(r["tracks"], [
                (4242, Ppd.ObjectClass.PEDESTRIAN, Ppd.TrackState.CONFIRMED, 100, 10, 55.5,
                 -3.25, Gst.CLOCK_TIME_NONE)])
            self.assertEqual(r["events"], [
                (9, "sudden-stop", 2 * Gst.SECOND, 5 * Gst.SECOND, Ppd.ObjectClass.PEDESTRIAN,
                 7.5, 1, 4242)])
            self.assertIn('"type":"sudden-stop"', r["json"])

    def test_json_parse_error_is_a_glib_error(self):
        buf = Gst.Buffer.new()
        with self.assertRaises(GLib.Error) as ctx:
            Ppd.buffer_add_metas_from_json(buf, "{not json")
        self.assertIn("JSON", ctx.exception.message)
        self.assertIsNone(Ppd.buffer_get_ego_motion_meta(buf))


if __name__ == "__main__":
    sys.exit(unittest.main(verbosity=2))
