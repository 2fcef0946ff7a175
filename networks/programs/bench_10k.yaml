# The benchmark program: 10,000 rotations over the seven speeds (camdrum bench program).
name: Benchmark, 10000 rotations over seven speeds
description: Each preset in turn, 1428 or 1429 rotations, 10000 in all.
steps:
  - {speed_kmh: 12, rotations: 1428}
  - {speed_kmh: 18, rotations: 1428}
  - {speed_kmh: 20, rotations: 1429}
  - {speed_kmh: 25, rotations: 1429}
  - {speed_kmh: 35, rotations: 1429}
  - {speed_kmh: 40, rotations: 1429}
  - {speed_kmh: 45, rotations: 1428}
