# A short demonstration: every preset speed once, a few rotations each.
name: Demonstration, seven speeds
description: Runs each of the seven preset speeds for a few rotations, slowest first.
steps:
  - {speed_kmh: 12, rotations: 4}
  - {speed_kmh: 18, rotations: 5}
  - {speed_kmh: 20, rotations: 5}
  - {speed_kmh: 25, rotations: 6}
  - {speed_kmh: 35, rotations: 8}
  - {speed_kmh: 40, rotations: 9}
  - {speed_kmh: 45, rotations: 10}
