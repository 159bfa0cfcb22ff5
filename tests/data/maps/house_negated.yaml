# house.yaml's map stored as a PNG with inverted grey values (negate: 1).
image: house_negated.png
resolution: 0.05
origin: [-4.0, -3.0, 0.0]
negate: 1
occupied_thresh: 0.65
free_thresh: 0.196
start: [-3.0, -2.0]
target: [3.0, -2.0]
