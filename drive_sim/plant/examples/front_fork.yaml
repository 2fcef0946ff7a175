# A mountain-bike front fork on the rig's rotating beam (thesis §2.2.1), area tire.
rig:
  type: front_fork
  formulation: exact               # or: lever (the thesis's ratios, previous-step angles)
  m1_kg: 20.0                      # sprung: beam end, fork crown, ballast
  m2_kg: 2.5                       # unsprung: wheel, lower legs
  l1_m: 0.80                       # beam pivot -> fork top mount
  l2_m: 0.60                       # beam pivot -> sprung centre of gravity
  l3_m: 0.55                       # fork top mount -> wheel centre, at rest
  alpha0_deg: 0.0                  # beam angle to the horizontal at rest
  gamma0_deg: 20.0                 # fork angle to the vertical at rest
  spring: {k_N_per_m: 20000}
  damper: {c_compression_Ns_per_m: 600, c_rebound_Ns_per_m: 1200}
  tire: {model: area, k_N_per_m: 100000, c_Ns_per_m: 60, radius_m: 0.36, section_radius_m: 0.055,
         lift: true, frame_coupling: true}
drum: {speed_kmh: 12.0, radius_m: 0.5305}
cams:
  - {shape: cosine, height_m: 0.05, length_m: 0.20, s0_m: 1.20}
  - {shape: cosine, height_m: 0.03, length_m: 0.15, s0_m: 2.40}
  - {shape: cosine, height_m: 0.03, length_m: 0.15, s0_m: 3.00}
sensor: {rate_hz: 500}
free: [rig.tire.k_N_per_m, rig.tire.c_Ns_per_m]
