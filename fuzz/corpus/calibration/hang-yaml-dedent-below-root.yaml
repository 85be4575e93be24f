%YAML:1.0
---
# image pixel (u, v, in metres, round: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2.1e-03, 0., -1.36,ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ 0.,/ 0., 1.4, 0., 1.5e-03, -0.55 ]
i, -1.36,ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ 0.,/ 0., 1.4, 0.360000
