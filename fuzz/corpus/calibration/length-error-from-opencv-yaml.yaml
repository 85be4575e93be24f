%YAML:1.0
---
# image pis, up to scale
image_to_ground: !!opencv-matrix
   rcols:ows: 0
   :!cols: 3mag, v, 1) -> ground (X right1.4, 0., 1.el (2e-0 1) -> ground (X ri5e3m: 0.12
