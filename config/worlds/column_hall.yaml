# A 24 x 16 m hall with a 4 x 3 grid of square columns every 4.8 x 4 m (a
# car park, a warehouse): seen from between the columns, many places look
# alike. The route sweeps the rows between the columns and returns along
# the first row, closing the loop. Clear faces x 0 .. 24, y 0 .. 16.
# Format: docs/sim.md.
name: column_hall
ceiling_height: 3.5
walls:
  - {from: [-0.1, -0.1], to: [24.1, -0.1]}     # 0 south, face y = 0
  - {from: [24.1, -0.1], to: [24.1, 16.1]}     # 1 east, face x = 24
  - {from: [24.1, 16.1], to: [-0.1, 16.1]}     # 2 north, face y = 16
  - {from: [-0.1, 16.1], to: [-0.1, -0.1]}     # 3 west, face x = 0
openings:
  - {wall: 0, at: 12.1, width: 3.0, top: 2.5}  # loading gate (looks out into nothing)
obstacles:
  - {box: {center: [4.8, 4.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [9.6, 4.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [14.4, 4.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [19.2, 4.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [4.8, 8.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [9.6, 8.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [14.4, 8.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [19.2, 8.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [4.8, 12.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [9.6, 12.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [14.4, 12.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [19.2, 12.0, 1.75], size: [0.5, 0.5, 3.5]}}
  - {box: {center: [1.0, 15.2, 0.8], size: [1.6, 1.0, 1.6]}}      # pallets in two corners
  - {box: {center: [23.2, 0.9, 0.6], size: [1.2, 1.4, 1.2], yaw: 10}}
start: {x: 2.0, y: 2.0, yaw: 3}
route: [[21.5, 2.0], [22.0, 6.0], [2.5, 6.0], [2.0, 10.0], [21.5, 10.0], [22.0, 14.0], [2.5, 14.0], [1.8, 10.0],
        [1.8, 4.0], [3.0, 2.0], [14.0, 2.0]]
