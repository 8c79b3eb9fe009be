# State of the wheel velocity PID of Sec. IV, wheels 1, 2, 3.
std_msgs/Header header

geometry_msgs/Twist command     # m/s, rad/s: chassis-frame velocity command after limits
float64[3] reference            # rad/s, Omega_r* = G(q)^T qdot* (3)
float64[3] measured             # rad/s, Omega_r
float64[3] error                # rad/s, Omega~ = Omega_r - Omega_r*
float64[3] error_integral       # rad, theta~ = integral of Omega~
float64[3] error_derivative     # rad/s^2, filtered d Omega~/dt (on the measurement)
float64[3] torque               # N m, commanded after saturation
bool[3] saturated               # torque limit reached on this wheel
float64 lyapunov                # J, V = 1/2 theta~^T K_I theta~ + 1/2 Omega~^T K_D Omega~ + H
float64 lyapunov_rate           # W, dV/dt estimated from consecutive samples
