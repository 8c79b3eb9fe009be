# Torques commanded to the three wheel motors, in the wheel order of E (wheel 1, 2, 3).
# header.stamp is the time of the measured state this command answers (lockstep relies on it).
std_msgs/Header header

float64[3] torque  # N m, positive spin pushes the chassis counter-clockwise
