# Available water of one container, feel-and-appearance method (iwm/soil/assessment).
std_msgs/Header header
string container_id
string visit_id
float64 available_water_pct
float64 sigma_pct
string band
string band_description
float64 confidence
ModalityEstimate[] modalities
float64 vwc
float64 compliance_m_per_n
float64 lightness
