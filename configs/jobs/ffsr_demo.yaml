# The embedded demo: the seed paper's experiment (section 4) on the 4-DOF arm.
# T = 2 ms, tol = 2 um, vmax = 500 mm/s as in the paper; amax and jmax added so
# the motion starts and ends at rest with a jerk-limited, time-optimal feed.
format: nurbs-job/1
name: ffsr_demo
waypoints: ../../samples/ffsr_demo.yaml
robot: ../robots/ffsr4.yaml
period: 2ms
tol: 2um
vmax: 500mm/s
amax: 5m/s^2
jmax: 200m/s^3
