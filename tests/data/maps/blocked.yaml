# house.pgm with the target inside the closed room: no path, the import must refuse it.
image: house.pgm
resolution: 0.05
origin: [-4.0, -3.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start: [-3.0, -2.0]
target: [2.5, 1.5]
