# Sample job: samples/rectangle.yaml (a 100 x 200 mm rectangle taught by its
# corners) with every corner blended: the path passes 1 mm from each corner,
# on a curvature-continuous (G2) blend, and is exactly straight between them.
format: nurbs-job/1
name: rectangle
waypoints: ../../samples/rectangle.yaml
corners: blend
blend: 1mm
period: 2ms
tol: 2um
vmax: 250mm/s
amax: 2m/s^2
jmax: 50m/s^3
