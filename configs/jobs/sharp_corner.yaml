# Sample job: samples/sharp_corner.yaml at the paper's period, tolerance and speed,
# with |a| and jerk limits.
format: nurbs-job/1
name: sharp_corner
waypoints: ../../samples/sharp_corner.yaml
period: 2ms
tol: 2um
vmax: 500mm/s
amax: 5m/s^2
jmax: 200m/s^3
