%YAML:1.0
---
image_width: 64
image_height: 48
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   :data: [ 50, 0, 31.5, 0, 50, 23.5, 0, 0, 1 ]
;y: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0, 0, 0, 0, 0 ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 50, 0, 0, 0, 1, 0, 0, 0, 1 ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   d|: d
   data: [ -90, 0, 0 ]
