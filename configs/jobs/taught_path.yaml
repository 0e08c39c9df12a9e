# Sample job: a long taught path of 600 points recorded in mm (CSV).
format: nurbs-job/1
name: taught_path
waypoints: ../../samples/taught_path.csv
units: mm
period: 2ms
tol: 2um
vmax: 500mm/s
amax: 5m/s^2
jmax: 200m/s^3
