# The estimated pose of one object of the task description, with the symmetries of its
# shape so that a consumer may use any equivalent pose. Produced by euroc_vision.

# Status values.
uint8 NOT_FOUND=0
uint8 FOUND=1
uint8 AMBIGUOUS=2

# The object's name, as a key of `objects` in the task description.
string name
# The pose of the object's own origin (the frame its shape list in the description is
# given in), usually in "world"; stamp: simulation time of the data it was estimated from.
geometry_msgs/PoseStamped pose
# NOT_FOUND (pose meaningless), FOUND, or AMBIGUOUS (several candidates fit about as well;
# pose is the best one).
uint8 status
# Quality of the fit: the fraction (0..1) of model points with a scene point within the
# matching distance; larger is better. 0 when NOT_FOUND.
float64 fitness
# Number of scene points that supported the estimate.
uint32 point_count
# Rotations (unit quaternions in the object frame, about its origin) that leave the shape
# unchanged: pose * q is an equivalent pose for each q. The identity may be omitted.
geometry_msgs/Quaternion[] discrete_symmetries
# For shapes of revolution: the unit axis (object frame, through its origin) of continuous
# rotational symmetry; the zero vector if there is none.
geometry_msgs/Vector3 continuous_symmetry_axis
