# The HMI's settings beside the tag table (networks/hmi_tags.yaml).
# Alarms: active while the condition holds; their history is kept in the state folder.
alarms:
  - {id: comm_fault, when: Comm_Fault == true, text: "Kommunikationsfel: ingen kontakt med frekvensomvandlaren"}
  - {id: temperature_stop, when: Stop_Temperature == true, text: "Temperaturstopp: en termometer utanför sitt intervall"}
  - {id: thermocouple_fault, when: Stop_TC_Fault == true, text: "Termoelementfel: trådbrott eller orimligt värde"}
  - {id: count_limit, when: Count_Limit_Reached == true, text: "Varvgräns nådd"}
  # The program has no drive-fault tag yet: a start the drive refused is the nearest sign.
  - {id: drive_fault, when: Drive_Fault == true, text: "Fel i frekvensomvandlaren: den vägrade ett kommando (undantag 04); återställs med Initiering"}
# Trends: drum speed and the four thermocouples, the last ten minutes.
trends:
  speed: Speed_Actual_kmh
  temperatures: [TC1_C, TC2_C, TC3_C, TC4_C]
  window_s: 600
# Momentary push buttons (true while pressed, for at least two PLC cycles); every other
# writable Bool is a switch.
buttons: [Init_Button, Program_Button, Manual_Button, Start_Button, Stop_Button, Reset_Button,
          Preset1_Write, Preset2_Write, Preset3_Write, Preset4_Write, Preset5_Write, Preset6_Write, Preset7_Write]
