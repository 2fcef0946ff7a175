# A test program of your own (docs/program.md, "Test programs"): steps of a preset speed and a number
# of drum revolutions, run in order.
#   camdrum run examples/program.yaml
#   camdrum life examples/program.yaml --run drive_sim/plant/examples/front_fork.yaml --settings examples/life_settings.yaml
name: Example, three speeds
description: A short warm-up at 12 km/h, then 25 and 40 km/h, a few rotations each.
steps:
  - {speed_kmh: 12, rotations: 3}
  - {speed_kmh: 25, rotations: 5}
  - {speed_kmh: 40, rotations: 6}
