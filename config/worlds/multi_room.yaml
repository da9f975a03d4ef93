# An office floor of six rooms off a central corridor, with doors between
# neighbouring rooms, for the SLAM benchmark: the route goes from the
# corridor through two rooms and their connecting door back to the corridor
# (a loop through doors), then the same on the other side, and ends where it
# started. Clear faces: outer x 0 .. 30, y 0 .. 16; corridor y 6.5 .. 9.5;
# partitions at x = 10 and 20. Doors 1.6 m wide. Format: docs/sim.md.
name: multi_room
ceiling_height: 2.8
walls:
  - {from: [-0.1, -0.1], to: [30.1, -0.1]}     # 0 south facade, face y = 0
  - {from: [30.1, -0.1], to: [30.1, 16.1]}     # 1 east facade, face x = 30
  - {from: [30.1, 16.1], to: [-0.1, 16.1]}     # 2 north facade, face y = 16
  - {from: [-0.1, 16.1], to: [-0.1, -0.1]}     # 3 west facade, face x = 0
  - {from: [0, 6.4], to: [30, 6.4]}            # 4 corridor south wall, face y = 6.5 (corridor side)
  - {from: [0, 9.6], to: [30, 9.6]}            # 5 corridor north wall, face y = 9.5
  - {from: [10.0, 0], to: [10.0, 6.3]}         # 6 partition S1 | S2
  - {from: [20.0, 0], to: [20.0, 6.3]}         # 7 partition S2 | S3
  - {from: [10.0, 9.7], to: [10.0, 16]}        # 8 partition N1 | N2
  - {from: [20.0, 9.7], to: [20.0, 16]}        # 9 partition N2 | N3
openings:
  - {wall: 4, at: 7.0, width: 1.6, top: 2.1}   # door corridor -> S1 (x 6.2 .. 7.8)
  - {wall: 4, at: 17.0, width: 1.6, top: 2.1}  # door corridor -> S2
  - {wall: 4, at: 25.0, width: 1.6, top: 2.1}  # door corridor -> S3
  - {wall: 5, at: 5.0, width: 1.6, top: 2.1}   # door corridor -> N1
  - {wall: 5, at: 15.0, width: 1.6, top: 2.1}  # door corridor -> N2
  - {wall: 5, at: 26.0, width: 1.6, top: 2.1}  # door corridor -> N3
  - {wall: 6, at: 3.0, width: 1.6, top: 2.1}   # door S1 | S2 (y 2.2 .. 3.8)
  - {wall: 8, at: 3.3, width: 1.6, top: 2.1}   # door N1 | N2 (y 12.2 .. 13.8)
  - {wall: 0, at: 15.1, width: 2.0, bottom: 0.9, top: 2.3}   # windows
  - {wall: 2, at: 5.1, width: 2.0, bottom: 0.9, top: 2.3}
obstacles:
  - {box: {center: [2.0, 1.0, 0.375], size: [1.6, 0.8, 0.75]}}            # S1 desks
  - {box: {center: [4.5, 5.6, 0.9], size: [1.2, 0.5, 1.8]}}               # S1 cabinet
  - {box: {center: [14.0, 0.8, 0.375], size: [2.0, 0.8, 0.75]}}           # S2 table
  - {cylinder: {center: [18.8, 1.2], radius: 0.3, height: 1.0}}           # S2 plant
  - {box: {center: [25.0, 3.0, 0.375], size: [1.4, 2.4, 0.75], yaw: 15}}  # S3 meeting table
  - {box: {center: [1.2, 14.8, 0.9], size: [1.6, 0.5, 1.8]}}              # N1 shelf
  - {box: {center: [8.5, 15.2, 0.375], size: [1.6, 0.8, 0.75]}}           # N1 desk
  - {box: {center: [18.9, 15.0, 0.4], size: [1.4, 1.0, 0.8], yaw: -10}}   # N2 sofa
  - {box: {center: [12.0, 10.3, 0.6], size: [1.0, 0.6, 1.2]}}             # N2 printer
  - {box: {center: [28.5, 13.0, 0.375], size: [1.2, 2.0, 0.75]}}          # N3 desk
  - {box: {center: [22.0, 9.25, 0.45], size: [1.2, 0.4, 0.9]}}            # corridor bench
start: {x: 2.0, y: 8.0, yaw: -3}
route: [[5.6, 8.0], [7.0, 7.0], [7.0, 4.6], [8.0, 3.0], [12.0, 3.0], [15.5, 3.2], [17.0, 4.8], [17.0, 7.2],
        [15.8, 8.0], [6.5, 8.0], [5.0, 9.0], [5.0, 11.6], [6.5, 13.0], [13.0, 13.0], [14.8, 11.8], [15.0, 9.0],
        [13.8, 8.0], [3.0, 8.0]]
