# A 14 x 10 m bay for the calibration drive (robobim calibrate --sim,
# launch/calibration_drive.launch): open floor in the middle for the
# figure-eight (two 2 m circles about (5, 5) and (9, 5)), structure at every
# height around it for both LiDARs. Format: docs/sim.md.
name: calibration_bay
ceiling_height: 3.0
walls:
  - {from: [0, 0], to: [14, 0]}
  - {from: [14, 0], to: [14, 10]}
  - {from: [14, 10], to: [0, 10]}
  - {from: [0, 10], to: [0, 0]}
  - {from: [7, 10], to: [7, 8.3]}
  - {from: [3.5, 0], to: [3.5, 1.2]}
obstacles:
  - {box: {center: [1.4, 1.6, 0.5], size: [1.0, 0.8, 1.0], yaw: 0.3}}
  - {box: {center: [12.4, 1.5, 0.6], size: [1.5, 0.6, 1.2], yaw: 0}}
  - {box: {center: [12.2, 8.4, 0.4], size: [0.8, 0.8, 0.8], yaw: 0.7}}
  - {box: {center: [1.6, 8.2, 0.9], size: [1.2, 0.5, 1.8], yaw: -0.4}}
  - {cylinder: {center: [7.0, 1.3], radius: 0.25, height: 3.0}}
  - {cylinder: {center: [11.0, 9.0], radius: 0.3, height: 3.0}}
  - {cylinder: {center: [3.0, 9.0], radius: 0.2, height: 3.0}}
start: {x: 7.0, y: 5.0, yaw: 90}           # degrees (docs/sim.md): heading +y
