"""Validation and discovery: what the simulation gets wrong, the cause, the extension, the gain.

`camdrum validate` (cli.py) on suspension runs (discover.py, with the effect library in
effects.py) or damper dyno recordings (dyno.py); `camdrum bench discovery` (bench.py)
on synthetic runs with a hidden effect (synthetic.py). See docs/discovery.md.
"""
