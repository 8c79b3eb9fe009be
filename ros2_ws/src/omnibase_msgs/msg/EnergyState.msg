# Energy bookkeeping of the port-Hamiltonian model (paper Sec. III-D): H(t) - H(0) = supplied - dissipated.
std_msgs/Header header

float64 hamiltonian        # J, kinetic co-energy H = 1/2 p^T M^-1 p (19)
float64 supplied_power     # W, u^T y: wheel torques and external wrench into the base
float64 dissipated_power   # W, wheel viscous friction
float64 supplied_energy    # J, integral of u^T y since the last reset
float64 dissipated_energy  # J, integral of the dissipated power since the last reset
float64 balance_residual   # J, (H - H0) - (supplied_energy - dissipated_energy); round-off for a passive integrator
