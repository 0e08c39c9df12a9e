# Sample job: samples/spiral.yaml at the paper's period, tolerance and speed,
# with |a| and jerk limits.
format: nurbs-job/1
name: spiral
waypoints: ../../samples/spiral.yaml
period: 2ms
tol: 2um
vmax: 500mm/s
amax: 5m/s^2
jmax: 200m/s^3
