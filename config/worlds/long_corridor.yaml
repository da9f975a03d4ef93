# A 60 m long featureless corridor (2.6 m wide, plain walls) between two
# halls, for the SLAM benchmark: in its middle both ends are 30 m away, past
# the navigation LiDAR's usable range, so nothing fixes the position along
# the corridor but the wheels. The route drives from the west hall to the
# east hall, turns there, comes back and closes the loop in the west hall.
# Clear faces: corridor x 0 .. 60, y 0 .. 2.6; halls x -8 .. 0 and
# 60 .. 68, y -3 .. 5.6. Format: docs/sim.md.
name: long_corridor
ceiling_height: 2.8
walls:
  - {from: [-0.1, -0.1], to: [60.1, -0.1]}     # 0 corridor south, face y = 0
  - {from: [-0.1, 2.7], to: [60.1, 2.7]}       # 1 corridor north, face y = 2.6
  - {from: [-8.1, -3.1], to: [0.1, -3.1]}      # 2 west hall south, face y = -3
  - {from: [-8.1, 5.7], to: [0.1, 5.7]}        # 3 west hall north, face y = 5.6
  - {from: [-8.1, -3.1], to: [-8.1, 5.7]}      # 4 west hall west, face x = -8
  - {from: [0.1, -3.1], to: [0.1, -0.1]}       # 5 west hall east (south part), face x = 0
  - {from: [0.1, 2.7], to: [0.1, 5.7]}         # 6 west hall east (north part)
  - {from: [59.9, -3.1], to: [68.1, -3.1]}     # 7 east hall south, face y = -3
  - {from: [59.9, 5.7], to: [68.1, 5.7]}       # 8 east hall north, face y = 5.6
  - {from: [68.1, -3.1], to: [68.1, 5.7]}      # 9 east hall east, face x = 68
  - {from: [59.9, -3.1], to: [59.9, -0.1]}     # 10 east hall west (south part), face x = 60
  - {from: [59.9, 2.7], to: [59.9, 5.7]}       # 11 east hall west (north part)
obstacles:
  - {box: {center: [-6.5, 4.6, 0.5], size: [1.2, 0.8, 1.0]}}
  - {box: {center: [-7.4, -1.5, 0.9], size: [0.6, 1.4, 1.8]}}
  - {cylinder: {center: [-2.0, -2.2], radius: 0.3, height: 2.8}}
  - {box: {center: [66.0, 4.8, 0.4], size: [1.6, 0.6, 0.8], yaw: 20}}
  - {box: {center: [67.4, 0.0, 0.9], size: [0.6, 1.0, 1.8]}}
  - {cylinder: {center: [62.5, -2.2], radius: 0.25, height: 2.8}}
start: {x: -5.0, y: 1.3, yaw: 0}
route: [[62.0, 1.3], [64.5, 1.3], [65.0, 3.5], [63.0, 4.0], [61.5, 1.3], [-2.0, 1.3], [-4.5, 1.3], [-5.0, 3.8],
        [-3.0, 4.2], [-1.5, 1.3], [8.0, 1.3]]
