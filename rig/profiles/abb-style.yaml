# A generic drive in the style of the ABB Drives / Danfoss FC fieldbus profiles:
# flat holding registers from PDU address 0 (S7 DATA_ADDR 40001 + address),
# a control word with run bits, a status word, and the speed reference scaled
# 0..16384 = 0..max_hz. Shows that the drive model does not depend on the NFO map.
# Every field is `assumed`: this is an illustration of the family, not one product.
name: abb-style
description: Control word + 16384-scaled reference, flat register map
addressing: {scheme: flat}
read_functions: [3]
write_functions: [6, 16]
modes: {local: 0, bus: 1}            # CONTROL_PLACE parameter
command:
  style: bits
  run_mask: 0x0009                   # bit0 ON and bit3 RUN both set = run
  reset_bit: 7                       # rising edge resets faults
status_bits: {ready: 0, running: 2, fault: 3, at_setpoint: 8, remote: 9}
exceptions: {not_in_bus_mode: 1, faulted: 4, out_of_range: 3}
fault_codes: {comm_loss: 0x7510}     # "fieldbus communication loss"
limits:
  max_hz: 80.0
  accel_s_per_50hz: 5.0
  decel_s_per_50hz: 5.0
  presets_hz: [16.1, 24.15, 26.83, 33.54, 46.96, 53.67, 60.38]
fields:
  - {name: CONTROL_WORD,  address: 0,  role: command,       type: uint16, access: read-write, status: assumed}
  - {name: REFERENCE,     address: 1,  role: setpoint_hz,   type: int16,  scale: 204.8, unit: Hz, access: read-write, min: -80, max: 80, status: assumed, description: "16384 = max_hz (80 Hz)"}
  - {name: STATUS_WORD,   address: 2,  role: status_word,   type: uint16, status: assumed}
  - {name: ACTUAL_FREQ,   address: 3,  role: output_hz,     type: int16,  scale: 204.8, unit: Hz, status: assumed, description: "16384 = max_hz"}
  - {name: CURRENT,       address: 4,  role: current_a,     type: uint16, scale: 10,   unit: A, status: assumed}
  - {name: POWER,         address: 5,  role: power_w,       type: int16,  scale: 0.01, unit: W, status: assumed, description: 0.1 kW}
  - {name: COS_PHI,       address: 6,  role: power_factor,  type: uint16, scale: 100,  status: assumed}
  - {name: MOTOR_SPEED,   address: 7,  role: motor_rpm,     type: int16,  scale: 1,    unit: rpm, status: assumed}
  - {name: FAULT_CODE,    address: 8,  role: fault_code,    type: uint16, status: assumed}
  - {name: CONTROL_PLACE, address: 10, role: mode,          type: uint16, access: read-write, min: 0, max: 1, status: assumed, description: "0 local panel, 1 fieldbus"}
  - {name: OP_HOURS,      address: 12, role: operating_h,   type: uint32, scale: 10, unit: h, status: assumed}
  - {name: PRESET_1,      address: 20, role: preset_1,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_2,      address: 21, role: preset_2,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_3,      address: 22, role: preset_3,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_4,      address: 23, role: preset_4,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_5,      address: 24, role: preset_5,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_6,      address: 25, role: preset_6,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_7,      address: 26, role: preset_7,      type: uint16, scale: 100, unit: Hz, access: read-write, min: 0, max: 80, status: assumed}
  - {name: PRESET_SEL,    address: 27, role: preset_select, type: uint16, access: read-write, min: 0, max: 7, status: assumed}
  - {name: ACCEL_TIME,    address: 30, role: accel_s,       type: uint16, scale: 10, unit: s, access: read-write, min: 0.1, max: 1800, status: assumed}
  - {name: DECEL_TIME,    address: 31, role: decel_s,       type: uint16, scale: 10, unit: s, access: read-write, min: 0.1, max: 1800, status: assumed}
