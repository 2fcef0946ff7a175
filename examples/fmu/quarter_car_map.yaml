# The map of examples/fmu/quarter_car_fmu.py's FMU for `camdrum run --plant fmu:QuarterCar.fmu`.
# Its only input is the road height under the tire; its temperature (in K) goes to thermocouple 1
# (channel 0, damper oil).
inputs:
  road_height: road_height
outputs:
  travel: travel
  tire_force: tire_force
  damper_temperature: damper_temperature
units:
  damper_temperature: K     # PythonFMU writes no units into the FMU: the map says it
