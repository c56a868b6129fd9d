# The soil surface of one container (iwm/soil/surface), base frame, metres.
std_msgs/Header header
string container_id
string request_id
string status
string reason
geometry_msgs/Point center
geometry_msgs/Point g_min
geometry_msgs/Point target
float64[4] plane
uint32 inliers
float64 residual_m
float64 tilt_deg
uint32 soil_pixels
float64 soil_lightness
float64 soil_chroma
float64 reference_lightness
float64 soil_texture
