# A hand-made 8 x 6 m map in the ROS map_server format (0.05 m pixels): border, a wall with a
# passage above it, an unknown (grey) corner and a closed room without a door.
image: house.pgm
resolution: 0.05
origin: [-4.0, -3.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
# bugjax extras: the episode's start, start heading and target (world metres, radians).
start: [-3.0, -2.0]
start_heading: 0.0
target: [3.0, -2.0]
