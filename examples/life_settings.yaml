# Life-test settings (docs/life.md): every field has a default; these are the ones most often changed.
#   camdrum life examples/program.yaml --run drive_sim/plant/examples/front_fork.yaml --settings examples/life_settings.yaml
fatigue:
  spring: {slope: 5.0, ref_range_N: 1000.0, ref_cycles: 1.0e6}   # Basquin S–N line for the force range
  damper: {slope: 5.0, ref_range_N: 1000.0, ref_cycles: 1.0e6}
cooling: {on: true, method: fan, limit_c: 40.0}
