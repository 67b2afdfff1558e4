# Velocity and acceleration limit of one joint (m/s, m/s^2 or rad/s, rad/s^2).
float64 max_velocity
float64 max_acceleration
