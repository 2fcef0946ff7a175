# nfo-sinus with its seven presets in Hz x10 (0.1 Hz), like the drive's known frequency
# ADIs 124/125/195: the other reading of the unknown preset ADIs. With it the drum speeds
# miss by up to 0.037 km/h (docs/program.md, Accuracy); the default nfo-sinus profile
# assumes 0.01 Hz presets instead. Everything else is as in nfo-sinus.yaml.
# NFO Sinus IP20 over Modbus RTU: the NFO ADI scheme (NFO Drives manual, 2021).
# Register of ADI n = 0x020C + 4*n (0-based PDU address; S7 DATA_ADDR = 40001 + it).
# One access must start at an ADI's base register and cover at most that ADI's words.
# `status: known` = from the manual; `assumed` = our choice, to be checked against
# the real drive (the "Communication supplement" ver 2.03 was not obtainable).
name: nfo-sinus-hz10
description: NFO Sinus IP20 VFD, ADI register scheme, Hz x10 frequencies and presets (variant)
addressing:
  scheme: adi
  base: 0x020C
  stride: 4
  word_order: big            # 32-bit ADIs: high word first (assumed; Anybus interfaces send the low word first: little)
  word_order_status: assumed
read_functions: [3, 4]       # assumed: input registers mirror the holding registers
write_functions: [6, 16]
modes: {local: 1, auto: 2, bus: 3}          # MODE ADI 34: 1 manual, 2 auto, 3 bus (known)
command:                                     # SMODE ADI 35 (known)
  style: value
  stop: 0
  run_terminal: 0x081        # run from terminal (knob) setpoint
  run_input: 0x101           # run from input (bus) setpoint
exceptions:
  not_in_bus_mode: 1         # assumed: 01 = "server in the wrong state" (Modbus spec)
  faulted: 4                 # assumed
  out_of_range: 3
fault_codes:
  comm_loss: 0x0041          # assumed code for bus watchdog trip
  comm_loss_status: assumed
limits:
  max_hz: 80.0               # assumed; the 45 km/h preset needs 60.4 Hz
  accel_s_per_50hz: 5.0      # assumed factory ramp
  decel_s_per_50hz: 5.0
  # The program's seven drum speeds 12, 18, 20, 25, 35, 40, 45 km/h at 16.1 Hz per 12 km/h.
  presets_hz: [16.1, 24.2, 26.8, 33.5, 47.0, 53.7, 60.4]
fields:
  - {name: SPEED_SET,  adi: 20,  role: setpoint_rpm,  type: int16,  scale: 1,    unit: rpm, access: read-write, min: -4800, max: 4800, status: known, description: input speed setpoint}
  - {name: CTRL_SPEED, adi: 21,  role: motor_rpm,     type: int16,  scale: 1,    unit: rpm, status: known, description: control speed}
  - {name: ROTOR_SPEED, adi: 22, role: rotor_rpm,     type: int16,  scale: 1,    unit: rpm, status: known, description: rotor speed}
  - {name: MODE,       adi: 34,  role: mode,          type: uint16, access: read-write, status: known, description: "1 manual, 2 auto, 3 bus"}
  - {name: SMODE,      adi: 35,  role: command,       type: uint16, access: read-write, status: known, description: "0 stop, 0x081 run terminal setpoint, 0x101 run input setpoint"}
  - {name: OP_TIME,    adi: 39,  role: operating_h,   type: uint32, scale: 100,  unit: h, status: known, description: operating time}
  - {name: RUN_TIME,   adi: 40,  role: running_h,     type: uint32, scale: 100,  unit: h, status: known, description: running time}
  - {name: I_RMS,      adi: 120, role: current_a,     type: int32,  scale: 1000, unit: A, status: known, description: motor current (SINT32 mA)}
  - {name: P_OUT,      adi: 121, role: power_w,       type: int32,  scale: 1,    unit: W, status: known, description: output power}
  - {name: COS_PHI,    adi: 122, role: power_factor,  type: int16,  scale: 1000, status: known, description: power factor x1000}
  - {name: FREQ_SET,   adi: 124, role: setpoint_hz,   type: int16,  scale: 10,   unit: Hz, access: read-write, min: -80, max: 80, status: known, description: input frequency setpoint}
  - {name: FREQ_OUT,   adi: 125, role: output_hz,     type: int16,  scale: 10,   unit: Hz, status: known, description: stator (actual) frequency}
  - {name: CTRL_FREQ,  adi: 195, role: control_hz,    type: int16,  scale: 10,   unit: Hz, status: known, description: control frequency (read-only)}
  # Not in the manual: ADIs 140-151 were invented for the emulator and lie inside the range the
  # real drive's ADIs use (20-195), so on a real drive they may be other parameters. emulator_only:
  # the program never writes them to a real drive. Check them with `camdrum probe`, then correct them here.
  - {name: PRESET_1,   adi: 140, role: preset_1,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_2,   adi: 141, role: preset_2,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_3,   adi: 142, role: preset_3,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_4,   adi: 143, role: preset_4,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_5,   adi: 144, role: preset_5,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_6,   adi: 145, role: preset_6,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_7,   adi: 146, role: preset_7,      type: int16,  scale: 10, unit: Hz, access: read-write, min: 0, max: 80, status: assumed, emulator_only: true}
  - {name: PRESET_SEL, adi: 147, role: preset_select, type: uint16, access: read-write, min: 0, max: 7, status: assumed, emulator_only: true, description: "0 input setpoint, 1..7 preset n"}
  - {name: ACC_TIME,   adi: 148, role: accel_s,       type: uint16, scale: 10, unit: s, access: read-write, min: 0.1, max: 600, status: assumed, emulator_only: true, description: seconds per 50 Hz up}
  - {name: DEC_TIME,   adi: 149, role: decel_s,       type: uint16, scale: 10, unit: s, access: read-write, min: 0.1, max: 600, status: assumed, emulator_only: true, description: seconds per 50 Hz down}
  - {name: FAULT,      adi: 150, role: fault_code,    type: uint16, status: assumed, emulator_only: true, description: "active fault code, 0 none"}
  - {name: FAULT_RST,  adi: 151, role: fault_reset,   type: uint16, access: read-write, min: 0, max: 1, status: assumed, emulator_only: true, description: write 1 to reset}
