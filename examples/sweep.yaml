# A design sweep (docs/life.md, "camdrum sweep"): `life` over a Latin-hypercube set of damper and spring
# configurations × two programs, on Dask; one Parquet row per configuration, resumable.
#   camdrum sweep examples/sweep.yaml
# Paths are relative to this file.
name: damper and spring
run: ../drive_sim/plant/examples/quarter_car.yaml   # relative to this file
programs: [front_fork, cyclic_multispeed]           # shipped names or files
settings: null                                      # optional life settings (e.g. life_settings.yaml)
evaluate: life                                      # or: simulate (duration_s of plain simulation)
sampling: {method: lhs, n: 40, seed: 1}             # grid | random | lhs
parameters:
  rig.damper.c_compression_Ns_per_m: {low: 600, high: 1500}
  rig.spring.k_N_per_m: {low: 20000, high: 40000, log: true}
  life.cooling.limit_c: {values: [35, 45]}
out: damper_sweep.parquet
