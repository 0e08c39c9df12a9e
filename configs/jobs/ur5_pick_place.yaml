# Sample job: a pick-and-place taught on a UR5 (samples/ur5_pick_place.csv,
# mm, no attributes). The pick and the place reverse the path, so the fit
# stops there exactly (a warning says so); vmax 250 mm/s, amax 2 m/s^2,
# jmax 50 m/s^3.
format: nurbs-job/1
name: ur5_pick_place
waypoints: ../../samples/ur5_pick_place.csv
units: mm
robot: ../robots/ur5.yaml
period: 2ms
tol: 2um
vmax: 250mm/s
amax: 2m/s^2
jmax: 50m/s^3
