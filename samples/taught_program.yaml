# Waypoint format 2: a point is [x, y, z] or a mapping with attributes.
# Bare lengths are in the file's units (feed in units per second); dwell in s.
format: nurbs-waypoints/2
name: taught_program
units: mm
points:
  - [450, -150, 250]
  - {p: [450, -150, 200], stop: true, dwell: 0.3s, name: grip}   # rest 0.3 s here
  - [450, -100, 230]
  - {p: [500, 0, 250], blend: 2mm}                                # pass within 2 mm of the corner
  - {p: [450, 100, 250], feed: 100mm/s}                           # 100 mm/s from the previous point
  - [425, 140, 245]
  - {p: [400, 150, 200], name: release}
