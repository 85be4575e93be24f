%YAML:1.0
---
fx: 960.5
fy: 961.25
cx: 640
cy: 360
image_width: 1280
image_height: 720
