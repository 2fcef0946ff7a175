# Test conditions of the BRFD recordings (see README.md); read by `camdrum validate`.
# Both files share one setting (one force table): the band tension is a condition of each test,
# so holding one file out asks whether a table fitted at one tension predicts the other.
files:
  2Hz36lbtension0.5amplitude.csv:
    setting: brfd_2Hz_0.5in
    band_tension_lbf: 36
    frequency_Hz: 2.0
    amplitude_in: 0.5
  2Hz30lbtension0.5amplitude.csv:
    setting: brfd_2Hz_0.5in
    band_tension_lbf: 30
    frequency_Hz: 2.0
    amplitude_in: 0.5
