%YAML:1.0
---
# image pixel (u, v, 1) -> ground (X right, Z forward, 1) in metres, up to scale
image_to_ground: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2.1e-03, 0., -1.36, 0., 0., 1.4, 0., 1.5e-03, -0.55 ]
image_width: 1280
image_height: 720
points: 6
rms_error_m: 0.12
