format: stereomap-calib/1
image_width: 320
image_height: 240
rectified: true
fx: 250
fy: 250
cx: 159.5
cy: 119.5
baseline_mm: 90
mount:
  yaw_deg: 270
  offset_x_mm: 216
  offset_y_mm: 0
  height_mm: 470
  tilt_deg: 0
