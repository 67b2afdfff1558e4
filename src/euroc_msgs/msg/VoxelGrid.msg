# A dense, axis-aligned occupancy grid in the header's frame, for consumers without an
# OctoMap library (motion, grasping). Published latched by euroc_vision on
# /euroc_vision/voxels. Space never observed is UNKNOWN and is not free for planning.
#
# Cell (ix, iy, iz) covers [origin + (ix, iy, iz) * resolution, origin + (ix+1, iy+1,
# iz+1) * resolution) and is stored at data[ix + size_x * (iy + size_y * iz)]
# (x fastest, then y, then z). euroc_common.conversions turns it into a numpy array
# indexed [ix, iy, iz] and back.

# Cell values.
uint8 FREE=0
uint8 OCCUPIED=1
uint8 UNKNOWN=2

# Stamp: simulation time of the newest data in the grid; frame_id: "world".
std_msgs/Header header
# The outer corner of cell (0, 0, 0) (its minimum x, y and z), metres, in header.frame_id.
geometry_msgs/Point origin
# Edge length of a cell (cells are cubes), metres; > 0.
float64 resolution
# Number of cells along x, y and z.
uint32 size_x
uint32 size_y
uint32 size_z
# One value (FREE, OCCUPIED or UNKNOWN) per cell, x fastest; size_x*size_y*size_z bytes.
uint8[] data
