# A grasp candidate that euroc_grasping dropped, and why.

# Reasons (values of `reason`).
string OUT_OF_STROKE=out_of_stroke
string FINGER_DEPTH=finger_depth
string COLLISION=collision
string UNREACHABLE=unreachable
string NO_PLACE=no_place
string NOT_CHECKED=not_checked
string WEAK_HOLD=weak_hold

string label
string family
string reason
# Details: which part collided with what, the width against the stroke, which pose had
# no IK solution.
string detail
# The candidate's grasp pose (world; identity when it never got one).
geometry_msgs/Pose grasp
