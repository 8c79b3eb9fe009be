# Ground forces that keep the wheels rolling without slip: the Lagrange multipliers of (10)-(12), Remark 4.
# header.frame_id names the frame of chassis_wrench (the fixed frame, odom).
std_msgs/Header header

float64[3] multiplier      # N m, lambda_i = r F_ri, wheels 1, 2, 3
float64[3] traction_force  # N, F_ri along each wheel's drive direction
geometry_msgs/Wrench chassis_wrench  # N, N m: F = G(q) lambda (4) acting on the chassis, fixed frame
