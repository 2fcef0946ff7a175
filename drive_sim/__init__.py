"""The emulated NFO Sinus drive: register profiles, the VFD model, the Modbus RTU slave and its transports.

- `profile`: register maps as YAML data (`profiles/nfo-sinus.yaml`, `profiles/abb-style.yaml`)
- `drive`, `motor`: the VFD and its induction motor
- `inertial_load`, `coupling`: a drum behind the gear stage, stepped with the drive
- `rtu`, `slave`, `faults`: frames, CRC, line timing, the slave's rules, fault injection
- `server`, `pty`, `cli`: the slave on a serial port, a pty pair or TCP (`camdrum drive`)
- `bench`: `camdrum bench drive`
"""
