#!/usr/bin/env python3
"""A small RTSP server for tests: serves a video file at its own pace.

    rtsp_server.py PORT VIDEO.webm      -> rtsp://127.0.0.1:PORT/drive

VP8 in WebM, repacketised without decoding. Prints "ready" once listening,
and "playing" when the first client's stream is ready to start.
"""
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer  # noqa: E402

Gst.init(None)
port, video = sys.argv[1], sys.argv[2]
server = GstRtspServer.RTSPServer.new()
server.set_address("127.0.0.1")
server.set_service(port)
factory = GstRtspServer.RTSPMediaFactory.new()
# The server's udpsink syncs to the clock: the file goes out as a camera would.
quoted = '"%s"' % video.replace("\\", "\\\\").replace('"', '\\"')
factory.set_launch("( filesrc location=%s ! matroskademux ! rtpvp8pay name=pay0 pt=96 )" % quoted)
factory.set_shared(True)


def on_prepared(media):
    print("playing", flush=True)


factory.connect("media-configure", lambda f, media: media.connect("prepared", on_prepared))
server.get_mount_points().add_factory("/drive", factory)
if server.attach(None) == 0:
    sys.exit("cannot listen on 127.0.0.1:%s" % port)
print("ready", flush=True)
GLib.MainLoop().run()
