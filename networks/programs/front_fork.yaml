# The customer's front-fork life-cycle program (thesis fig. 27). The thesis shows
# the screen without values; the speed and the count below are ours, typical of
# a fork endurance run, to be set to the customer's figures.
name: Front fork, customer
description: Constant 25 km/h over the cams until the count limit.
steps:
  - {speed_kmh: 25, rotations: 20000}
