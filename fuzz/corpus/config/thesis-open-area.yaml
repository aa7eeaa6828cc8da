preset: thesis-open-area
matcher: {max_disparity: 32, occlusion_penalty: 7}
hss: 4
meld: {mask: 12}
floor: {mode: floor, min_obstacle_height_mm: 80}
distance: {model: pinhole, offset_px: 1.5}
grid: {resolution_mm: 50}
overlay: {enabled: true, hit_probability: 0.8}
mount: {yaw_deg: 90, tilt_deg: 20}
