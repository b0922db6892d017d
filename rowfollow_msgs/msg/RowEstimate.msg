# The row estimate of rowfollow's row_follow node after one scan.
# Frame: the LiDAR's (x forward, y left); distances in metres, angles in
# radians, counter-clockwise positive.

std_msgs/Header header      # the scan's stamp and frame
float32 d_left              # distance to the left row line, m
float32 d_right             # distance to the right row line, m
float32 heading             # heading to the rows, rad (nose toward the left row positive)
float32 cte                 # cross-track error 0.5 (d_right - d_left), m (left of centre positive)
float32 lane_width          # d_left + d_right, m
bool valid_left             # the left row was seen in this scan
bool valid_right            # the right row was seen in this scan
float32 reference_heading   # the guidance's reference heading, rad
float32 speed               # commanded forward speed, m/s (0 when stopped)
float32 yaw_rate            # commanded yaw rate, rad/s (0 when stopped)
bool driving                # false while the safety rules hold the robot
string stop_reason          # why it is stopped (empty while driving)
string state                # where in the field ("in row 1/2", "turning 1R (across)", ...)
