# Scripted faults for training and interlock tests, all within 20 s of PLC time:
#   camdrum run --actions examples/scripted_faults.yaml --timeout 20
# Given actions replace the default script (press Init, Program, Start at 0.1, 0.4 and 0.7 s), so this
# file starts the bench itself, and starts it again after each stop.
actions:
  - {at: 0.1s, press: Init_Button}                      # bus mode
  - {at: 0.4s, press: Program_Button}                   # program control
  - {at: 0.7s, press: Start_Button}                     # the demo program runs
  - {at: 1s, set: {TC1_Active: true, TC1_Upper: 60}}    # thermometer 1 may stop the motor above 60 °C
  - {at: 3s, cut: cable, for: 4s}                       # nothing passes: the drive's watchdog trips, and after
                                                        # three failed attempts the PLC stops for comm loss
  - {at: 8s, press: Init_Button}                        # the line is back: initialise and start again
  - {at: 8.5s, press: Start_Button}
  - {at: 12s, thermocouple: {TC1: 95}}                  # TC1 reads 95 °C: the temperature interlock stops it
