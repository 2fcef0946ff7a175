rig:
  type: quarter_car
  m1_kg: 15.0                      # sprung mass
  m2_kg: 2.5                       # unsprung mass
  spring: {k_N_per_m: 30000}
  damper: {c_compression_Ns_per_m: 900, c_rebound_Ns_per_m: 1800}
  tire: {model: point, k_N_per_m: 120000, c_Ns_per_m: 60, radius_m: 0.36}
drum: {speed_kmh: 12.0, radius_m: 0.5305}
cams:
  - {shape: cosine, height_m: 0.05, length_m: 0.20, s0_m: 1.20}
  - {shape: cosine, height_m: 0.03, length_m: 0.15, s0_m: 2.40}
sensor: {rate_hz: 500}
