# Sample job: the UR5 pick-and-place with the gripper pointing down, turning
# 90 deg about the vertical between the pick and the place (orientation taught,
# the waypoints' rpy in degrees); the tool's angular speed and acceleration
# limited to 60 deg/s and 300 deg/s^2.
format: nurbs-job/1
name: ur5_pick_place_oriented
waypoints: ../../samples/ur5_pick_place_oriented.csv
units: mm
angle_units: deg
robot: ../robots/ur5.yaml
orientation: taught
period: 2ms
tol: 2um
vmax: 250mm/s
amax: 2m/s^2
jmax: 50m/s^3
wmax: 60deg/s
alphamax: 300deg/s^2
