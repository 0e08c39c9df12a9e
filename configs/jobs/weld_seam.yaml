# Sample job: samples/weld_seam.yaml at the paper's period, tolerance and speed,
# with |a| and jerk limits.
format: nurbs-job/1
name: weld_seam
waypoints: ../../samples/weld_seam.yaml
period: 2ms
tol: 2um
vmax: 500mm/s
amax: 5m/s^2
jmax: 200m/s^3
