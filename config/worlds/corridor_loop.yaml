# A ring corridor around a block of offices, for the SLAM benchmark's loop
# closure (scripts/bench slam): 3 m wide, 68 m around its centre line, with
# pilasters every 4 m on the outer wall (a corridor that looks the same
# every few metres) and a few one-off features (a bench, a cabinet, a
# recess). Clear faces: outer x 0 .. 26, y 0 .. 14; inner block x 3 .. 23,
# y 3 .. 11. Wall centre lines are 0.1 m outside the faces (walls 0.2 m).
# The route drives 1.2 laps counter-clockwise, so it closes the loop at the
# start and drives on over the first metres again. Format: docs/sim.md.
name: corridor_loop
ceiling_height: 2.8
walls:
  - {from: [-0.1, -0.1], to: [26.1, -0.1]}     # 0 outer south, face y = 0
  - {from: [26.1, -0.1], to: [26.1, 14.1]}     # 1 outer east, face x = 26
  - {from: [26.1, 14.1], to: [-0.1, 14.1]}     # 2 outer north, face y = 14
  - {from: [-0.1, 14.1], to: [-0.1, -0.1]}     # 3 outer west, face x = 0
  - {from: [3.1, 3.1], to: [22.9, 3.1]}        # 4 inner south, face y = 3
  - {from: [22.9, 3.1], to: [22.9, 10.9]}      # 5 inner east, face x = 23
  - {from: [22.9, 10.9], to: [3.1, 10.9]}      # 6 inner north, face y = 11
  - {from: [3.1, 10.9], to: [3.1, 3.1]}        # 7 inner west, face x = 3
openings:
  - {wall: 4, at: 9.9, width: 1.0, top: 2.1}   # office doors into the block (dark rooms behind)
  - {wall: 6, at: 5.9, width: 1.0, top: 2.1}
obstacles:
  # pilasters on the outer wall, every 4 m (the corridor repeats itself)
  - {box: {center: [4.0, 0.15, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [8.0, 0.15, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [12.0, 0.15, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [16.0, 0.15, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [20.0, 0.15, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [4.0, 13.85, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [8.0, 13.85, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [12.0, 13.85, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [16.0, 13.85, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [20.0, 13.85, 1.4], size: [0.4, 0.3, 2.8]}}
  - {box: {center: [25.85, 5.0, 1.4], size: [0.3, 0.4, 2.8]}}
  - {box: {center: [25.85, 9.0, 1.4], size: [0.3, 0.4, 2.8]}}
  - {box: {center: [0.15, 5.0, 1.4], size: [0.3, 0.4, 2.8]}}
  - {box: {center: [0.15, 9.0, 1.4], size: [0.3, 0.4, 2.8]}}
  # one-off features
  - {box: {center: [14.0, 13.75, 0.45], size: [1.8, 0.5, 0.9]}}     # bench, north leg
  - {box: {center: [25.7, 12.2, 0.9], size: [0.6, 1.2, 1.8]}}      # cabinet, north-east corner
  - {box: {center: [0.3, 2.0, 0.8], size: [0.6, 0.8, 1.6]}}        # vending machine, south-west
  - {cylinder: {center: [17.5, 3.25], radius: 0.2, height: 0.8}}   # bin by the inner wall
start: {x: 6.0, y: 1.5, yaw: 2}
route: [[24.5, 1.5], [24.5, 12.5], [1.5, 12.5], [1.5, 1.5], [14.0, 1.5]]
