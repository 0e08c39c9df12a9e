# Sample job: a UR5 weld seam (samples/ur5_weld_seam.yaml) at 20 mm/s with the
# torch at a fixed angle to the seam: orientation tangent holds the first
# waypoint's orientation relative to the path's rotation-minimizing frame, so
# the angle between the torch axis and the seam stays constant while the path
# turns. The tool's angular speed and acceleration are limited.
format: nurbs-job/1
name: ur5_weld_seam
waypoints: ../../samples/ur5_weld_seam.yaml
robot: ../robots/ur5.yaml
orientation: tangent
period: 2ms
tol: 2um
vmax: 20mm/s
amax: 0.5m/s^2
jmax: 10m/s^3
wmax: 30deg/s
alphamax: 200deg/s^2
