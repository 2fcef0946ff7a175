alarms:
  - {id: comm_fault, when: Comm_Fault == true, text: Kommunikationsfel}
  - {id: temperature_stop, when: Temp_Stop == true, text: Temperaturstopp}
  - {id: count_limit, when: Count_Limit_Reached == true, text: Varvgräns nådd}
  - {id: drive_fault, when: Drive_Fault == true, text: Fel i frekvensomvandlaren}
  - {id: overheat, when: Temp_1 > 90, text: Temperatur 1 över 90 °C}
trends:
  speed: Speed_Kmh
  temperatures: [Temp_1, Temp_2, Temp_3, Temp_4]
  window_s: 60
buttons: [Init_Button, Start_Button, Stop_Button]
