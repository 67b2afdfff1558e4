# An OctoMap, field for field the layout of octomap_msgs/Octomap (which Debian does not
# ship), so that tools that know that message can read it after a rename of the type.
# Published latched by euroc_vision on /euroc_vision/octomap.

# Stamp: simulation time of the newest cloud merged into the map; frame_id: "world".
std_msgs/Header header
# True: the binary (free/occupied only) stream of octomap::OcTree::writeBinaryData;
# false: the full stream of octomap::AbstractOcTree::write (with node payloads).
bool binary
# The octree class of the stream, as octomap names it ("OcTree", "ColorOcTree").
string id
# Edge length of the smallest cell, metres.
float64 resolution
# The serialised tree (the bytes of the stream above, reinterpreted as int8).
int8[] data
