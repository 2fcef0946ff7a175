# The HMI's settings beside the tag table (networks/hmi_tags.yaml).
# Alarms: active while the condition holds; their history is kept in the state folder.
# Classes: fault (red, acknowledge), warning (yellow, acknowledge), info (no acknowledgement).
alarms:
  - id: comm_fault
    when: Comm_Fault == true
    class: fault
    text: "Kommunikationsfel: ingen kontakt med frekvensomriktaren"
    text_en: "Communication fault: no contact with the drive"
  - id: drive_fault
    when: Drive_Fault == true
    class: fault
    text: "Fel i frekvensomriktaren: den vägrade ett kommando; återställs med Initiering"
    text_en: "Drive fault: the drive refused a command; reset it with Initialise"
  - id: write_fault
    screen: program
    when: Stop_Write_Fault == true
    class: fault
    text: "Skrivfel: frekvensomriktaren tog inte emot ett kommando under körning; den har stoppats"
    text_en: "Write fault: the running drive did not take a command; it has been stopped"
  - id: drive_stopped
    when: Drive_Stop_Cause == 1
    class: fault
    text: "Omriktaren stannade av sig själv: den rapporterar stopp (utlöst eller stoppad från annat håll); programmet har stoppats"
    text_en: "The drive stopped by itself: it reports stopped (tripped, or stopped from elsewhere); the program has been stopped"
  - id: drive_local
    when: Drive_Stop_Cause == 2
    class: fault
    text: "Omriktaren lämnade bussläget (lokal styrning) under körning; programmet har stoppats"
    text_en: "The drive left bus mode (local control) while running; the program has been stopped"
  - id: drive_no_output
    when: Drive_Stop_Cause == 3
    class: fault
    text: "Omriktaren ger ingen utfrekvens fast den ska köra; programmet har stoppats"
    text_en: "The drive gives no output frequency while it should run; the program has been stopped"
  - id: temperature_stop
    screen: temperature
    when: Stop_Temperature == true
    class: fault
    text: "Temperaturstopp"
    text_en: "Temperature stop"
    detail: Temp_Trip
  - id: thermocouple_fault
    screen: temperature
    when: Stop_TC_Fault == true
    class: fault
    text: "Termoelementfel: trådbrott eller orimligt värde på en aktiv termometer"
    text_en: "Thermocouple fault: broken wire or impossible reading on an active thermometer"
  - id: start_refused
    screen: program
    when: Start_Blocked == true
    class: warning
    text: "Start vägrad: ett stoppvillkor står kvar (går av sig självt när orsaken är borta)"
    text_en: "Start refused: a stop condition stands (clears itself once the cause is gone)"
  - id: count_limit
    screen: program
    when: Count_Limit_Reached == true
    class: info
    text: "Varvgräns nådd: programmet är klart"
    text_en: "Count limit reached: the program is done"

# Trends: drum speed and the four thermocouples, the last ten minutes, on fixed scales.
trends:
  speed: Speed_Actual_kmh
  temperatures: [TC1_C, TC2_C, TC3_C, TC4_C]
  window_s: 600
  scales: {"km/h": [0, 50], "°C": [0, 100]}

# Momentary push buttons (true while pressed, for at least two PLC cycles); every other
# writable Bool is a switch.
buttons: [Init_Button, Program_Button, Manual_Button, Start_Button, Stop_Button, Reset_Button,
          Preset1_Write, Preset2_Write, Preset3_Write, Preset4_Write, Preset5_Write, Preset6_Write, Preset7_Write]

# Limits that must stay ordered; a write that would break the order is refused.
limit_pairs:
  - {lower: TC1_Lower, upper: TC1_Upper}
  - {lower: TC2_Lower, upper: TC2_Upper}
  - {lower: TC3_Lower, upper: TC3_Upper}
  - {lower: TC4_Lower, upper: TC4_Upper}

# What a press should lead to; the panel reports a refusal instead of "pressed". A button
# with no check here is answered "sent to the PLC".
press_checks:
  Init_Button:
    done: [Drive_Bus_Standby == true, Req_Init == false, Write_Request == false]
    within_s: 3.0
    because: &no_contact
      - {when: Comm_Fault == true, text: "ingen kontakt med frekvensomriktaren", text_en: "no contact with the drive"}
  Program_Button:
    done: [Program_Mode == true]
  Manual_Button:
    done: [Manual_Mode == true, Req_Manual == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Stop_Button:
    done: [Program_Active == false, Req_Stop == false, Write_Request == false]
    within_s: 2.0
    because: *no_contact
  Reset_Button:
    # a revolution may pass between the reset and the look
    done: [Rotations_Since_Reset <= 1]
  Start_Button:
    done: [Program_Active == true, Req_Run == false, Write_Request == false]
    refused: Start_Refused == true
    within_s: 2.0
    because:
      - {when: Program_Mode == false, text: "Välj Program på startsidan först", text_en: "Select Program on the home screen first"}
      - {when: Comm_Fault == true, text: "ingen kontakt med frekvensomriktaren", text_en: "no contact with the drive"}
      - {when: Drive_Fault == true, text: "fel i frekvensomriktaren: tryck Initiering", text_en: "drive fault: press Initialise"}
      - {when: Stop_Temperature == true, text: "temperaturstopp står kvar", text_en: "a temperature stop stands"}
      - {when: Stop_TC_Fault == true, text: "termoelementfel står kvar", text_en: "a thermocouple fault stands"}
      - {when: Drive_Bus_Standby == false, text: "frekvensomriktaren är inte i bussläge: tryck Initiering", text_en: "the drive is not in bus mode: press Initialise"}
  Preset1_Write:
    done: [Req_Preset1 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset2_Write:
    done: [Req_Preset2 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset3_Write:
    done: [Req_Preset3 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset4_Write:
    done: [Req_Preset4 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset5_Write:
    done: [Req_Preset5 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset6_Write:
    done: [Req_Preset6 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
  Preset7_Write:
    done: [Req_Preset7 == false, Write_Request == false]
    within_s: 3.0
    because: *no_contact
