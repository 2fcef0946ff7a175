# camdrum life --durability: S–N, mean stress, gate, scatter and bins per channel (life/durability.py)
reference_cycles: 1.0e6            # damage-equivalent loads at this count
channels:
  damper_force_N:
    stress_per_unit: 0.05          # MPa per N at the critical spot (1: the load itself)
    sn: {Sc: 90, Nc: 2.0e6, m1: 5, Nd: 1.0e7, m2: 9}
    mean_stress: {method: goodman, ultimate: 500}
    gate: 20                       # in the channel's unit: cycles smaller than this are left out
    scatter: 2.0                   # life divided by this
    bins: {lo: -4000, hi: 4000, width: 100}
