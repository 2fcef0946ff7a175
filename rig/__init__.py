"""Facts of the rig and its drive that the program and the emulator both need.

The program (`networks`) and the emulated drive (`drive_sim`) stand side by side above
`plc`; neither imports the other. What both must agree on lives here: the drum's gear
and speed constants, the drive's register profile, and how the drive's YAML files read.
"""
