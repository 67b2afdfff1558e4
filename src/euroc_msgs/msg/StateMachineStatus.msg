# Introspection of the state machine, so that the harness can tell where the time went.
# Published by euroc_state_machine on /euroc_state_machine/status on every transition
# (and periodically).

# Phase values.
uint8 IDLE=0
uint8 SCAN=1
uint8 LOCATE=2
uint8 GRASP_PLANNING=3
uint8 MOTION_PLANNING=4
uint8 EXECUTION=5
uint8 GRIP=6
uint8 PLACE=7
uint8 RECOVERY=8
uint8 DONE=9

# Stamp: simulation time of the status; frame_id: empty.
std_msgs/Header header
# The name of the current state of the state machine (free text, e.g. "grasp red_cube").
string state
# The phase the current state belongs to (one of the constants above).
uint8 phase
# The object being handled (a key of `objects` in the description); empty if none.
string current_object
# The task queue still to do, in order (one entry per scheduled step, human-readable).
string[] pending
# The last transition: from which state, to which, and why.
string last_transition_from
string last_transition_to
string last_transition_reason
# How many recoveries (retries, re-plans, re-scans) have been used so far in this run.
uint32 recoveries_used
