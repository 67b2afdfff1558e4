# Joint telemetry; header.stamp is simulation time.
std_msgs/Header header
string[] joint_names
CommandedTelemetry commanded
MeasuredTelemetry measured
