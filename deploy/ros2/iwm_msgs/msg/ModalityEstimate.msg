# One modality's estimate inside a SoilAssessment ("probe", "feel", "appearance", "prior").
string modality
bool valid
float64 available_water_pct
float64 sigma_pct
string note
