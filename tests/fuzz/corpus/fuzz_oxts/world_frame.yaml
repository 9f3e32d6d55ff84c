oxts_origin:
  lat: 49.0
  lon: 8.4
  alt: 116
  roll: 0
  pitch: 0
  yaw: 1
  mercator_scale: 0.65
velo_from_imu: [1, 0, 0, 0.8, 0, 1, 0, -0.3, 0, 0, 1, 0.8]
first_day: "01"
