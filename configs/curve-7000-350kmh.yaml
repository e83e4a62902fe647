# High-speed curve: R = 7000 m with 175 mm cant at 350 km/h (values typical of Chinese 350 km/h
# lines; the unbalanced lateral acceleration is 0.20 m/s^2, a cant deficiency of 30 mm), 600 m
# transitions (cant rate 28 mm/s; an assumed length).  The paper's vehicle, slab track, spectrum
# and limits: the same study as paper-350kmh.yaml with the evaluation window (1000 m) inside the
# circular curve, after a 700 m lead-in over the entry transition.
# Caution: with this wheel-rail pair (S1002CN on CHN60, 1353 mm back-to-back, equivalent conicity
# about 0.015) the quasi-static curving offset (about -4.2 mm) sits where the single contact point
# jumps across the tread (-4.3 mm); the contact chatters and the raw-signal extremes of H and
# dP/P are dominated by it (docs/curved-track.md, "Known limitation").  contact.points: multi
# removes the chatter on rigid track without irregularity, but not the raw step-rate extremes on
# this slab track with irregularity (two samples, 300 m: H 66-69 kN with one point, 71-74 kN
# with every point; dP/P of the outer wheels 0.88-1.00 in both), so this study keeps the default.
name: curve-7000-350kmh
description: R = 7000 m, 175 mm cant, 600 m transitions, 350 km/h, PDEM (Sobol), window in the circular curve
line:
  curve: {radius: 7000 m, cant: 175 mm, transition: 600 m, length: 1100 m, start: 50 m}
sampling:
  method: sobol
  points: 128
  seed: 20190101
operation:
  speeds: [350 km/h]
solver:
  lead_in: 700 m
  evaluation_length: 1000 m
evaluation:
  limit_set: paper
