# Five targets added by config edit with the default study's settings only (merged over
# config/config.yaml), differing in aspect ratio a/b (1 to 1.5), height (0.25 to 0.4 m) and
# slope at the rim (zero, finite, vertical):
#   snakemake -c2 --configfile config/new-targets.yaml
# and with a four times larger search budget, in another working directory (same file names):
#   snakemake -c2 -d results-4x --configfile config/new-targets.yaml config/budget-4x.yaml
# README "Targets added by config edit" compares the two.
targets:
  elliptic-dome:     # elliptic paraboloid, a/b = 1.5, rim slopes 0.83 and 1.25
    surface: {formula: "0.25*(1 - x**2/0.36 - y**2/0.16)", a: 0.6, b: 0.4}
    rods: [10]
  cosine-bell:       # rim slope 0.94
    surface: {formula: "0.3*cos(pi/2*sqrt(x**2 + y**2)/0.5)", a: 0.5, b: 0.5}
    rods: [10]
  flat-rim-bell:     # zero slope at the rim
    surface: {formula: "0.4*(1 - (x**2 + y**2)/0.25)**2", a: 0.5, b: 0.5}
    rods: [10]
  spherical-cap:     # part of a sphere of radius 0.6 m, rim slope 1.51 (56 degrees)
    surface: {formula: "sqrt(0.36 - x**2 - y**2) - sqrt(0.11)", a: 0.5, b: 0.5}
    rods: [10]
  elliptic-cap:      # half ellipsoid, a/b = 1.25, vertical at the rim like the semi-ellipsoid
    surface: {formula: "0.25*sqrt(1 - x**2/0.25 - y**2/0.16)", a: 0.5, b: 0.4}
    rods: [10]
run_targets: [elliptic-dome, cosine-bell, flat-rim-bell, spherical-cap, elliptic-cap]
studies: {solvers: none, accuracy: none}
