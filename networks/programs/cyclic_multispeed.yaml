# Cyclic multi-speed program: the list of steps is run in order, each for its
# number of rotations, and the list repeated `cycles` times (network 16 writes
# the next speed when network 19's step counter reaches the step's rotations).
name: Cyclic, seven speeds
description: All seven presets in turn, 1000 rotations each, twice over.
steps:
  - {speed_kmh: 12, rotations: 1000}
  - {speed_kmh: 18, rotations: 1000}
  - {speed_kmh: 20, rotations: 1000}
  - {speed_kmh: 25, rotations: 1000}
  - {speed_kmh: 35, rotations: 1000}
  - {speed_kmh: 40, rotations: 1000}
  - {speed_kmh: 45, rotations: 1000}
cycles: 2
