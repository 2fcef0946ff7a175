# The Cam Drum program's tags: every tag of the five HMI screens (root, program,
# temperature, cooling, velocity) and the program's internal tags.
# Buttons are momentary: the HMI (or a scripted action) sets them and releases them.
# Generated layout, edited by hand: the process image follows docs/interfaces.md.
data_blocks:
  2: 96    # DB2 "Steps": the loaded test program
tags:

  # --- Root screen: initialise, program or manual control, drive status ---
  - {name: Init_Button, address: '%M10.0', type: Bool, access: read-write, screen: root, description: 'Initiering: put the drive in bus standby (MODE = bus); must precede any write'}
  - {name: Program_Button, address: '%M10.1', type: Bool, access: read-write, screen: root, description: 'Program: run the loaded test program from the PLC'}
  - {name: Manual_Button, address: '%M10.2', type: Bool, access: read-write, screen: root, description: 'Manuell: hand the drive back to its own knob (MODE = local); the PLC only monitors'}
  - {name: Program_Mode, address: '%M10.3', type: Bool, access: read, screen: root, description: Program control selected}
  - {name: Manual_Mode, address: '%M10.4', type: Bool, access: read, screen: root, description: Manual control selected}
  - {name: Drive_Bus_Standby, address: '%M10.5', type: Bool, access: read, screen: root, description: The drive reports MODE = bus (read back by network 6)}
  - {name: Comm_Fault, address: '%M10.6', type: Bool, access: read, screen: root, description: 'Alarm: communication with the drive lost (network 15, inferred)'}
  - {name: Comm_Error_Count, address: '%MW12', type: Int, access: read, min: 0, max: 32767, screen: root, description: Consecutive Modbus errors}
  - {name: Comm_Last_Status, address: '%MW14', type: Word, access: read, screen: root, description: STATUS of the last failed Modbus transaction}
  - {name: Drive_Mode, address: '%MW16', type: Int, access: read, screen: root, description: 'Drive MODE read back: 1 manual, 2 auto, 3 bus (nfo-sinus)'}
  - {name: Drive_Command, address: '%MW18', type: Word, access: read, screen: root, description: Drive run command read back (SMODE or control word)}
  - name: Drive_Output_Hz
    address: '%MD20'
    type: Real
    access: read
    unit: Hz
    screen: [root, velocity]
    description: Actual (stator) output frequency
  - {name: Drive_Setpoint_Hz, address: '%MD24', type: Real, access: read, unit: Hz, screen: root, description: Frequency the drive is heading for}
  - {name: Drive_Current_A, address: '%MD28', type: Real, access: read, unit: A, screen: root, description: 'Motor current, rms'}
  - {name: Drive_Power_W, address: '%MD32', type: Real, access: read, unit: W, screen: root, description: Output power}
  - {name: Drive_Power_Factor, address: '%MD36', type: Real, access: read, screen: root, description: Power factor cos phi}
  - {name: Drive_Rotor_Rpm, address: '%MD40', type: Real, access: read, unit: rpm, screen: root, description: Motor (rotor) speed}
  - {name: Drive_Operating_h, address: '%MD44', type: Real, access: read, unit: h, screen: root, description: Drive operating time}

  # --- Program screen ---
  - {name: Start_Button, address: '%M50.0', type: Bool, access: read-write, screen: program, description: 'Start the program (network 22: 500 ms set pulse)'}
  - {name: Stop_Button, address: '%M50.1', type: Bool, access: read-write, screen: program, description: 'Stop the motor (HMI stop trigger, network 17)'}
  - {name: Reset_Button, address: '%M50.2', type: Bool, access: read-write, screen: program, description: Reset rotations since reset (network 18)}
  - {name: Program_Active, address: '%M50.3', type: Bool, access: read, screen: program, description: 'The program''s active bit: the drive is commanded to run'}
  - {name: Motor_Fan, address: '%M50.4', type: Bool, access: read, screen: program, description: 'Motor-casing fan bit: set by a start, reset by a stop trigger'}
  - {name: Count_Limit_Reached, address: '%M50.5', type: Bool, access: read, screen: program, description: Rotations since reset have reached the count limit}
  - {name: Program_Completed, address: '%M50.6', type: Bool, access: read, screen: program, description: The program ran to its count limit}
  - {name: Start_Refused, address: '%M50.7', type: Bool, access: read, screen: program, description: 'The last start was refused: a stop trigger stood, or the drive rejected the run'}
  - {name: Drive_Fault, address: '%M51.6', type: Bool, access: read, screen: [root, program], description: 'The drive refused a command as faulted (exception 04, STATUS 16#8384); cleared once initialising has reset the fault'}
  - {name: Stop_Request, address: '%M51.0', type: Bool, access: read, screen: program, description: At least one stop trigger is active (network 17)}
  - {name: Stop_Count_Limit, address: '%M51.1', type: Bool, access: read, screen: program, description: 'Stop trigger: count limit reached (network 21)'}
  - name: Stop_Temperature
    address: '%M51.2'
    type: Bool
    access: read
    screen: [program, temperature]
    description: 'Stop trigger: an armed thermometer out of its interval (network 26)'
  - {name: Stop_HMI, address: '%M51.3', type: Bool, access: read, screen: program, description: 'Stop trigger: the stop button'}
  - name: Stop_TC_Fault
    address: '%M51.4'
    type: Bool
    access: read
    screen: [program, temperature]
    description: 'Stop trigger: an active thermometer is broken (network 27, inferred)'
  - {name: Stop_Write_Fault, address: '%M11.0', type: Bool, access: read, screen: [root, program], description: 'Stop trigger: a speed or run write to the running drive failed (network 5); the next start clears it'}
  - {name: Stop_Comm, address: '%M51.5', type: Bool, access: read, screen: program, description: 'Stop trigger: communication lost while running (network 15, inferred)'}
  - {name: Run_Pulse, address: '%M51.7', type: Bool, access: read, screen: program, description: 'Network 22''s 500 ms run pulse holds the start (ends early if a stop comes)'}
  - {name: Stop_Drive, address: '%M11.1', type: Bool, access: read, screen: [root, program], description: 'Stop trigger: the drive stopped by itself while the program ran (network 30, inferred); the next start clears it'}
  - {name: Drive_Stop_Cause, address: '%MW116', type: Int, access: read, min: 0, max: 3, screen: [root, program], description: 'Why network 30 raised Stop_Drive: 0 none, 1 the drive reads back stopped, 2 not in bus mode, 3 no output frequency'}
  - {name: Stop_Reason, address: '%MW52', type: Int, access: read, min: 0, max: 7, screen: program, description: 'Last stop: 0 none, 1 count limit, 2 temperature, 3 stop button, 4 thermocouple fault, 5 comm
      loss, 6 write failed, 7 the drive stopped by itself'}
  - {name: Stop_Count, address: '%MW54', type: Int, access: read, min: 0, max: 32767, screen: program, description: Stops since start-up}
  - {name: Speed_Wanted_kmh, address: '%MD56', type: Real, access: read, unit: km/h, screen: program, description: Wanted tangential drum speed (network 23)}
  - {name: Drum_Hz_Wanted, address: '%MD60', type: Real, access: read, unit: Hz, screen: program, description: Wanted rotational frequency of the drum (network 23)}
  - name: Speed_Actual_kmh
    address: '%MD64'
    type: Real
    access: read
    unit: km/h
    screen: [program, velocity]
    description: Tangential speed from the drive's actual frequency
  - {name: Rotations_Since_Reset, address: '%MD68', type: DInt, access: read, unit: rev, screen: program, description: HSC total minus the value stored at the last reset (network 18)}
  - {name: Count_Limit, address: '%MD72', type: DInt, access: read-write, unit: rev, min: 1, max: 100000000, screen: program, description: Rotations at which the program stops (network 21), retain: true}
  - {name: Time_Remaining_s, address: '%MD76', type: Real, access: read, unit: s, screen: program, description: Remaining rotations / wanted drum frequency (network 24)}
  - {name: Step_Number, address: '%MW80', type: Int, access: read, min: 0, max: 16, screen: program, description: Step of the cyclic program being run (1-based)}
  - {name: Steps_In_Program, address: '%MW82', type: Int, access: read, min: 0, max: 16, screen: program, description: Steps in the loaded program}
  - {name: Step_Rotations, address: '%MD84', type: DInt, access: read, unit: rev, screen: program, description: Rotations in the current step (network 19)}
  - {name: Step_Target, address: '%MD88', type: DInt, access: read, unit: rev, screen: program, description: Rotations the current step lasts}
  - {name: Cycle_Number, address: '%MW92', type: Int, access: read, min: 0, max: 32767, screen: program, description: Pass through the step list (1-based)}
  - {name: Cycles_In_Program, address: '%MW94', type: Int, access: read, min: 1, max: 32767, screen: program, description: Passes through the step list}
  - name: Active_Preset
    address: '%MW96'
    type: Int
    access: read
    min: 0
    max: 7
    screen: [program, velocity]
    description: Preset (1..7) the drive runs on
  - name: TC1_C
    address: '%MD100'
    type: Real
    access: read
    unit: °C
    screen: [program, temperature]
    description: Thermometer 1 (network 25)
  - name: TC2_C
    address: '%MD104'
    type: Real
    access: read
    unit: °C
    screen: [program, temperature]
    description: Thermometer 2 (network 25)
  - name: TC3_C
    address: '%MD108'
    type: Real
    access: read
    unit: °C
    screen: [program, temperature]
    description: Thermometer 3 (network 25)
  - name: TC4_C
    address: '%MD112'
    type: Real
    access: read
    unit: °C
    screen: [program, temperature]
    description: Thermometer 4 (network 25)

  # --- Temperature screen ---
  - {name: TC1_Lower, address: '%MD120', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Undre gräns: lower limit of thermometer 1', retain: true}
  - {name: TC1_Upper, address: '%MD124', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Övre gräns: upper limit of thermometer 1', retain: true}
  - {name: TC2_Lower, address: '%MD128', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Undre gräns: lower limit of thermometer 2', retain: true}
  - {name: TC2_Upper, address: '%MD132', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Övre gräns: upper limit of thermometer 2', retain: true}
  - {name: TC3_Lower, address: '%MD136', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Undre gräns: lower limit of thermometer 3', retain: true}
  - {name: TC3_Upper, address: '%MD140', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Övre gräns: upper limit of thermometer 3', retain: true}
  - {name: TC4_Lower, address: '%MD144', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Undre gräns: lower limit of thermometer 4', retain: true}
  - {name: TC4_Upper, address: '%MD148', type: Real, access: read-write, unit: °C, min: -50, max: 400, screen: temperature, description: 'Övre gräns: upper limit of thermometer 4', retain: true}
  - {name: TC1_Active, address: '%M152.0', type: Bool, access: read-write, screen: temperature, description: 'Aktiv/Inaktiv: thermometer 1 may stop the motor', retain: true}
  - {name: TC2_Active, address: '%M152.1', type: Bool, access: read-write, screen: temperature, description: 'Aktiv/Inaktiv: thermometer 2 may stop the motor', retain: true}
  - {name: TC3_Active, address: '%M152.2', type: Bool, access: read-write, screen: temperature, description: 'Aktiv/Inaktiv: thermometer 3 may stop the motor', retain: true}
  - {name: TC4_Active, address: '%M152.3', type: Bool, access: read-write, screen: temperature, description: 'Aktiv/Inaktiv: thermometer 4 may stop the motor', retain: true}
  - {name: TC1_Interval, address: '%M153.0', type: Bool, access: read, screen: temperature, description: 'Intervall light: thermometer 1 has reached lower + 1 °C and is armed'}
  - {name: TC2_Interval, address: '%M153.1', type: Bool, access: read, screen: temperature, description: 'Intervall light: thermometer 2 has reached lower + 1 °C and is armed'}
  - {name: TC3_Interval, address: '%M153.2', type: Bool, access: read, screen: temperature, description: 'Intervall light: thermometer 3 has reached lower + 1 °C and is armed'}
  - {name: TC4_Interval, address: '%M153.3', type: Bool, access: read, screen: temperature, description: 'Intervall light: thermometer 4 has reached lower + 1 °C and is armed'}
  - {name: TC1_Fault, address: '%M154.0', type: Bool, access: read, screen: temperature, description: 'Thermometer 1 broken wire or impossible reading (network 27, inferred)'}
  - {name: TC2_Fault, address: '%M154.1', type: Bool, access: read, screen: temperature, description: 'Thermometer 2 broken wire or impossible reading (network 27, inferred)'}
  - {name: TC3_Fault, address: '%M154.2', type: Bool, access: read, screen: temperature, description: 'Thermometer 3 broken wire or impossible reading (network 27, inferred)'}
  - {name: TC4_Fault, address: '%M154.3', type: Bool, access: read, screen: temperature, description: 'Thermometer 4 broken wire or impossible reading (network 27, inferred)'}

  # --- Cooling screen ---
  - {name: Cooling_Limit, address: '%MD160', type: Real, access: read-write, unit: °C, min: 0, max: 400, screen: cooling, description: Temperature above which the chosen cooling engages, retain: true}
  - {name: Cooling_Method, address: '%M164.0', type: Bool, access: read-write, screen: cooling, description: 'Method switch: false = 24 VDC air stream, true = 230 VAC fan', retain: true}
  - {name: Cooling_On, address: '%M164.1', type: Bool, access: read-write, screen: cooling, description: 'På/av: cooling system on', retain: true}
  - {name: Test_Air, address: '%M164.2', type: Bool, access: read-write, screen: cooling, description: 'Test luft: open the air-stream valve'}
  - {name: Test_Fan, address: '%M164.3', type: Bool, access: read-write, screen: cooling, description: 'Test fläkt: switch the fan outlet on'}
  - {name: Cooling_Demand, address: '%M164.4', type: Bool, access: read, screen: cooling, description: Cooling on and the hottest thermometer above the limit}
  - {name: Air_Run, address: '%M164.5', type: Bool, access: read, screen: cooling, description: Run signal of the air stream (network 28)}
  - {name: Fan_Run, address: '%M164.6', type: Bool, access: read, screen: cooling, description: Run signal of the fan (network 28)}
  - {name: Air_Valve, address: '%Q0.0', type: Bool, access: read, screen: cooling, description: 'Relay: 24 VDC air-stream valve'}
  - {name: Fan_Outlet, address: '%Q0.1', type: Bool, access: read, screen: cooling, description: 'Relay: 230 VAC fan outlet (main regulator)'}
  - {name: Motor_Casing_Fan, address: '%Q0.2', type: Bool, access: read, screen: cooling, description: 'Relay: fan in the motor casing'}

  # --- Velocity screen: the drive's seven preset frequencies ---
  - {name: Preset1_Hz, address: '%MD170', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 1 in the drive (12 km/h nominal)', retain: true}
  - {name: Preset2_Hz, address: '%MD174', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 2 in the drive (18 km/h nominal)', retain: true}
  - {name: Preset3_Hz, address: '%MD178', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 3 in the drive (20 km/h nominal)', retain: true}
  - {name: Preset4_Hz, address: '%MD182', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 4 in the drive (25 km/h nominal)', retain: true}
  - {name: Preset5_Hz, address: '%MD186', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 5 in the drive (35 km/h nominal)', retain: true}
  - {name: Preset6_Hz, address: '%MD190', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 6 in the drive (40 km/h nominal)', retain: true}
  - {name: Preset7_Hz, address: '%MD194', type: Real, access: read, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Nuvarande värde: preset 7 in the drive (45 km/h nominal)', retain: true}
  - {name: Preset1_Hz_New, address: '%MD200', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 1', retain: true}
  - {name: Preset2_Hz_New, address: '%MD204', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 2', retain: true}
  - {name: Preset3_Hz_New, address: '%MD208', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 3', retain: true}
  - {name: Preset4_Hz_New, address: '%MD212', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 4', retain: true}
  - {name: Preset5_Hz_New, address: '%MD216', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 5', retain: true}
  - {name: Preset6_Hz_New, address: '%MD220', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 6', retain: true}
  - {name: Preset7_Hz_New, address: '%MD224', type: Real, access: read-write, unit: Hz, min: 0, max: 80, screen: velocity, description: 'Ändra: new value for preset 7', retain: true}
  - {name: Preset1_Write, address: '%M228.0', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 1''s new value to the drive'}
  - {name: Preset2_Write, address: '%M228.1', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 2''s new value to the drive'}
  - {name: Preset3_Write, address: '%M228.2', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 3''s new value to the drive'}
  - {name: Preset4_Write, address: '%M228.3', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 4''s new value to the drive'}
  - {name: Preset5_Write, address: '%M228.4', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 5''s new value to the drive'}
  - {name: Preset6_Write, address: '%M228.5', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 6''s new value to the drive'}
  - {name: Preset7_Write, address: '%M228.6', type: Bool, access: read-write, screen: velocity, description: 'Ändra button: write preset 7''s new value to the drive'}
  - {name: Preset1_kmh, address: '%MD232', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 1}
  - {name: Preset2_kmh, address: '%MD236', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 2}
  - {name: Preset3_kmh, address: '%MD240', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 3}
  - {name: Preset4_kmh, address: '%MD244', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 4}
  - {name: Preset5_kmh, address: '%MD248', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 5}
  - {name: Preset6_kmh, address: '%MD252', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 6}
  - {name: Preset7_kmh, address: '%MD256', type: Real, access: read, unit: km/h, screen: velocity, description: Tangential speed of preset 7}

  # --- Internal: Modbus instructions (networks 1-2) ---
  - {name: MB_Comm_Req, address: '%M300.0', type: Bool, access: read, description: 'REQ of Modbus_Comm_Load: first scan or re-initialisation'}
  - {name: MB_Comm_Done, address: '%M300.1', type: Bool, access: read, description: DONE of Modbus_Comm_Load}
  - {name: MB_Comm_Error, address: '%M300.2', type: Bool, access: read, description: ERROR of Modbus_Comm_Load}
  - {name: MB_REQ, address: '%M300.3', type: Bool, access: read, description: 'REQ of Modbus_Master, set for one scan by networks 3-14'}
  - {name: MB_DONE, address: '%M300.4', type: Bool, access: read, description: DONE of Modbus_Master (one scan)}
  - {name: MB_BUSY, address: '%M300.5', type: Bool, access: read, description: BUSY of Modbus_Master}
  - {name: MB_ERROR, address: '%M300.6', type: Bool, access: read, description: ERROR of Modbus_Master (one scan)}
  - {name: MB_Comm_Status, address: '%MW302', type: Word, access: read, description: STATUS of Modbus_Comm_Load}
  - {name: MB_MODE, address: '%MW304', type: Int, access: read, min: 0, max: 2, description: 'MODE: 0 read, 1 write, 2 write multiple'}
  - {name: MB_DATA_ADDR, address: '%MD306', type: DInt, access: read, description: 'DATA_ADDR (S7 convention: 40001 + PDU address)'}
  - {name: MB_DATA_LEN, address: '%MW310', type: Int, access: read, min: 0, max: 125, description: DATA_LEN in registers}
  - {name: MB_STATUS, address: '%MW312', type: Word, access: read, description: STATUS of Modbus_Master}
  - {name: MB_Data0, address: '%MW320', type: Word, access: read, description: DATA_PTR buffer word 0 (DATA_PTR = %MW320)}
  - {name: MB_Data1, address: '%MW322', type: Word, access: read, description: DATA_PTR buffer word 1 (DATA_PTR = %MW320)}
  - {name: MB_Data2, address: '%MW324', type: Word, access: read, description: DATA_PTR buffer word 2 (DATA_PTR = %MW320)}
  - {name: MB_Data3, address: '%MW326', type: Word, access: read, description: DATA_PTR buffer word 3 (DATA_PTR = %MW320)}

  # --- Internal: send and receive logic (networks 3-16) ---
  - {name: Write_Request, address: '%M330.0', type: Bool, access: read, description: A write is loaded and waits for the bus (networks 3-5)}
  - {name: Comm_Reinit, address: '%M330.1', type: Bool, access: read, description: Re-initialise the port (network 15 -> network 1)}
  - {name: Step_Trigger, address: '%M330.2', type: Bool, access: read, description: 'Next step written: reset the step counter (network 16 -> 19)'}
  - {name: Write_Pending, address: '%M330.3', type: Bool, access: read, description: 'Some write command is requested (network 16): the read cycle waits'}
  - {name: Count_Reset_Request, address: '%M330.4', type: Bool, access: read, description: 'The restart rule asks network 18 to reset the count (network 20 -> 18, next scan)'}
  - {name: Run_Commanded, address: '%M330.6', type: Bool, access: read, description: 'The drive acknowledged a run and no stop since (network 4): a failed write then needs a stop (network 5)'}
  - {name: Run_Pulse_Stale, address: '%M330.5', type: Bool, access: read, description: 'The count-limit trigger stood at the start press: the run pulse waits for the reset (network 22)'}
  - {name: Bus_Owner, address: '%MW332', type: Int, access: read, min: 0, max: 2, description: 'Who holds the bus: 0 nobody, 1 read cycle, 2 write'}
  - {name: Read_Step, address: '%MW334', type: Int, access: read, min: 0, max: 8, description: Read-cycle step (networks 6-14)}
  - {name: Write_Addr, address: '%MD336', type: DInt, access: read, description: DATA_ADDR of the loaded write}
  - {name: Write_Len, address: '%MW340', type: Int, access: read, min: 1, max: 2, description: Registers of the loaded write}
  - {name: Write_Data0, address: '%MW342', type: Word, access: read, description: First register of the loaded write}
  - {name: Write_Data1, address: '%MW344', type: Word, access: read, description: Second register of the loaded write}
  - {name: Write_Kind, address: '%MW346', type: Int, access: read, min: 0, max: 20, description: 'What the loaded write is: 1 init, 2 manual, 3 speed, 4 run, 5 stop, 10+k preset k'}
  - {name: Req_Init, address: '%M350.0', type: Bool, access: read, description: 'Write request: MODE = bus'}
  - {name: Req_Manual, address: '%M350.1', type: Bool, access: read, description: 'Write request: MODE = local'}
  - {name: Req_Speed, address: '%M350.2', type: Bool, access: read, description: 'Write request: select the active step''s preset'}
  - {name: Req_Run, address: '%M350.3', type: Bool, access: read, description: 'Write request: run'}
  - {name: Req_Stop, address: '%M350.4', type: Bool, access: read, description: 'Write request: stop'}
  - {name: Req_Fault_Reset, address: '%M350.5', type: Bool, access: read, description: 'Write request: reset a drive fault (after initialising)'}
  - {name: Req_Preset1, address: '%M351.0', type: Bool, access: read, description: 'Write request: preset 1''s new value'}
  - {name: Req_Preset2, address: '%M351.1', type: Bool, access: read, description: 'Write request: preset 2''s new value'}
  - {name: Req_Preset3, address: '%M351.2', type: Bool, access: read, description: 'Write request: preset 3''s new value'}
  - {name: Req_Preset4, address: '%M351.3', type: Bool, access: read, description: 'Write request: preset 4''s new value'}
  - {name: Req_Preset5, address: '%M351.4', type: Bool, access: read, description: 'Write request: preset 5''s new value'}
  - {name: Req_Preset6, address: '%M351.5', type: Bool, access: read, description: 'Write request: preset 6''s new value'}
  - {name: Req_Preset7, address: '%M351.6', type: Bool, access: read, description: 'Write request: preset 7''s new value'}
  - {name: HSC1_Count, address: '%ID1000', type: DInt, access: read, unit: rev, screen: program, description: 'HSC1: once-per-revolution pulses from the drum counter'}
  - {name: Count_Reset_Value, address: '%MD360', type: DInt, access: read, unit: rev, description: HSC total at the last reset (network 18), retain: true}
  - {name: Step_Reset_Value, address: '%MD364', type: DInt, access: read, unit: rev, description: HSC total at the start of the step (network 19)}
  - {name: TC1_Raw, address: '%IW96', type: Int, access: read, unit: 0.1 °C, description: 'SM 1231 TC channel 0: 0.1 °C, 32767 = wire break'}
  - {name: TC2_Raw, address: '%IW98', type: Int, access: read, unit: 0.1 °C, description: 'SM 1231 TC channel 1: 0.1 °C, 32767 = wire break'}
  - {name: TC3_Raw, address: '%IW100', type: Int, access: read, unit: 0.1 °C, description: 'SM 1231 TC channel 2: 0.1 °C, 32767 = wire break'}
  - {name: TC4_Raw, address: '%IW102', type: Int, access: read, unit: 0.1 °C, description: 'SM 1231 TC channel 3: 0.1 °C, 32767 = wire break'}

  # --- Internal: the loaded test program's step table (DB2) ---
  - {name: Step1_Preset, address: '%DB2.DBW0', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 1 (0 = unused)}
  - {name: Step1_Rotations, address: '%DB2.DBD2', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 1}
  - {name: Step2_Preset, address: '%DB2.DBW6', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 2 (0 = unused)}
  - {name: Step2_Rotations, address: '%DB2.DBD8', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 2}
  - {name: Step3_Preset, address: '%DB2.DBW12', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 3 (0 = unused)}
  - {name: Step3_Rotations, address: '%DB2.DBD14', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 3}
  - {name: Step4_Preset, address: '%DB2.DBW18', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 4 (0 = unused)}
  - {name: Step4_Rotations, address: '%DB2.DBD20', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 4}
  - {name: Step5_Preset, address: '%DB2.DBW24', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 5 (0 = unused)}
  - {name: Step5_Rotations, address: '%DB2.DBD26', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 5}
  - {name: Step6_Preset, address: '%DB2.DBW30', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 6 (0 = unused)}
  - {name: Step6_Rotations, address: '%DB2.DBD32', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 6}
  - {name: Step7_Preset, address: '%DB2.DBW36', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 7 (0 = unused)}
  - {name: Step7_Rotations, address: '%DB2.DBD38', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 7}
  - {name: Step8_Preset, address: '%DB2.DBW42', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 8 (0 = unused)}
  - {name: Step8_Rotations, address: '%DB2.DBD44', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 8}
  - {name: Step9_Preset, address: '%DB2.DBW48', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 9 (0 = unused)}
  - {name: Step9_Rotations, address: '%DB2.DBD50', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 9}
  - {name: Step10_Preset, address: '%DB2.DBW54', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 10 (0 = unused)}
  - {name: Step10_Rotations, address: '%DB2.DBD56', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 10}
  - {name: Step11_Preset, address: '%DB2.DBW60', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 11 (0 = unused)}
  - {name: Step11_Rotations, address: '%DB2.DBD62', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 11}
  - {name: Step12_Preset, address: '%DB2.DBW66', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 12 (0 = unused)}
  - {name: Step12_Rotations, address: '%DB2.DBD68', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 12}
  - {name: Step13_Preset, address: '%DB2.DBW72', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 13 (0 = unused)}
  - {name: Step13_Rotations, address: '%DB2.DBD74', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 13}
  - {name: Step14_Preset, address: '%DB2.DBW78', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 14 (0 = unused)}
  - {name: Step14_Rotations, address: '%DB2.DBD80', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 14}
  - {name: Step15_Preset, address: '%DB2.DBW84', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 15 (0 = unused)}
  - {name: Step15_Rotations, address: '%DB2.DBD86', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 15}
  - {name: Step16_Preset, address: '%DB2.DBW90', type: Int, access: read, min: 0, max: 7, screen: program, description: Preset of step 16 (0 = unused)}
  - {name: Step16_Rotations, address: '%DB2.DBD92', type: DInt, access: read, unit: rev, min: 0, max: 10000000, screen: program, description: Rotations of step 16}
