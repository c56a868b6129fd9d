# One container's water balance and schedule (iwm/greenhouse/container_status).
std_msgs/Header header
string container_id
string slot
string texture
string location
float64 depletion_mm
float64 depletion_sigma_mm
float64 taw_mm
float64 raw_mm
float64 available_water_pct
builtin_interfaces/Time last_visit
builtin_interfaces/Time next_visit_due
float64 last_irrigation_l
uint32 visits
string operator_hold
