# A street-motorcycle swingarm with coilover on the rig (thesis §2.2.2).
# Hardpoints [m] in the frame's rest coordinates, origin at the rig's beam pivot, y up.
rig:
  type: swingarm
  formulation: exact
  m1_kg: 90.0                      # sprung: frame, ballast
  m2_kg: 20.0                      # unsprung: wheel, swingarm share
  l2_m: 0.80                       # beam pivot -> sprung centre of gravity
  a_m: [0.90, 0.00]                # swingarm pivot
  b_m: [1.10, -0.06]               # lower shock mount (on the swingarm)
  c_m: [1.50, -0.10]               # wheel centre
  s_m: [1.05, 0.26]                # upper shock mount (on the frame)
  spring:
    compression_travel_m: [0.000, 0.010, 0.020, 0.030, 0.040, 0.050, 0.060]
    compression_force_N:  [0.0,   950,   1900,  2850,  3800,  4900,  6400]
    rebound_travel_m:     [0.000, 0.010, 0.020, 0.030, 0.040, 0.050, 0.060]
    rebound_force_N:      [0.0,   950,   1900,  2850,  3800,  4750,  5900]
    initial_compression_m: 0.012
  damper:
    velocity_m_per_s: [-1.0, -0.5, -0.25, -0.1, -0.05, 0.0, 0.05, 0.1, 0.25, 0.5, 1.0]
    force_N:          [-3200, -2100, -1300, -650, -350, 0.0, 180, 330, 700, 1150, 1800]
  tire: {model: point, k_N_per_m: 200000, c_Ns_per_m: 200, radius_m: 0.30, lift: true}
drum: {speed_kmh: 18.0, radius_m: 0.5305}
cams:
  - {shape: cosine, height_m: 0.03, length_m: 0.25, s0_m: 1.20}
sensor: {rate_hz: 500}
