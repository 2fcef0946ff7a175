"""An independent truth model for the discovery's test suite: not the plant's kernel talking to itself.

`model.py` simulates the rigs with scipy's `solve_ivp` (LSODA, adaptive steps) and its own
kinematics, with hidden effects in forms other than the candidates': a rigid-ring or
tandem elliptical-cam enveloping filter, a polytropic air spring with an unknown chamber,
an elastomer bump stop, Stribeck friction, a Bouc–Wen hysteretic damper mount, a tire
that cannot pull, a damping that fades exponentially with a two-node oil/body heat
balance, a drum speed with ripple, a second-order sensor filter, and causes outside the
library (an eccentric drum, an unlisted obstacle). `suite.py` makes the cases the bench
and the tests run. See docs/discovery.md.
"""
