# Tight curve with flange contact: R = 700 m, 120 mm cant, 120 m transitions, at five speeds from
# cant excess (60 km/h) through the balance speed (about 85 km/h) to 165 mm cant deficiency
# (130 km/h).  The paper's vehicle on the default CRTS II slab track.  The leading wheelset of each
# bogie runs in flange contact (its stiff primary yaw guidance keeps it from steering radially).
# The evaluation window (lead-in 170 m, then 360 m) lies inside the circular curve; the report
# plots Q/P, H and the track shift force versus cant deficiency.  Code limits (the paper's
# Q/P 0.15 is a tangent-track value).
name: curve-700-tight
description: R = 700 m, 120 mm cant, 60-130 km/h (cant excess to 165 mm deficiency), flange contact, PDEM
line:
  curve: {radius: 700 m, cant: 120 mm, transition: 120 m, length: 400 m, start: 30 m}
sampling:
  method: sobol
  points: 32
  seed: 20190101
operation:
  speeds: [60 km/h, 85 km/h, 100 km/h, 115 km/h, 130 km/h]
solver:
  lead_in: 170 m
  evaluation_length: 360 m
  output_spacing: 0.15 m
evaluation:
  limit_set: code
