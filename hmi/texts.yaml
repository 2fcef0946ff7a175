# The panel's texts, Swedish as on the bench and English behind the language switch.
# ui: labels of the screens; lists: a tag's code shown as text; info: the i button per screen.
ui:
  nav.overview: {sv: Översikt, en: Overview}
  nav.root: {sv: Start, en: Home}
  nav.program: {sv: Program, en: Program}
  nav.temperature: {sv: Temp, en: Temp}
  nav.cooling: {sv: Kylning, en: Cooling}
  nav.velocity: {sv: Hastighet, en: Speed}
  nav.trend: {sv: Trend, en: Trend}
  nav.alarms: {sv: Larm, en: Alarms}
  info.button: {sv: Information om bilden, en: About this screen}
  logout: {sv: Logga ut, en: Log out}
  close: {sv: Stäng, en: Close}
  conn.on: {sv: Förbunden med PLC:n, en: Connected to the PLC}
  conn.off: {sv: Ingen förbindelse, en: Not connected}
  conn.none: {sv: "Ingen förbindelse med HMI-servern", en: "No connection to the HMI server"}
  role.operator: {sv: operatör, en: operator}
  role.viewer: {sv: betraktare, en: viewer}
  role.engineer: {sv: ingenjör, en: engineer}
  role.lab: {sv: "labb (endast läsning)", en: "lab (read-only)"}
  switch.on: {sv: På, en: "On"}
  switch.off: {sv: Av, en: "Off"}
  unit.rev: {sv: varv, en: rev}
  go.program: {sv: "Program ›", en: "Program ›"}
  go.cooling: {sv: "Kylning ›", en: "Cooling ›"}
  go.temperature: {sv: "Temperatur ›", en: "Temperature ›"}
  go.velocity: {sv: "Hastighet ›", en: "Velocity ›"}
  go.library: {sv: "Välj program ›", en: "Choose program ›"}

  state.running: {sv: Kör, en: Running}
  state.stopping: {sv: Stoppar, en: Stopping}
  state.stopped: {sv: Stoppad, en: Stopped}
  state.refused: {sv: Vägrad, en: Refused}
  state.fault: {sv: Fel, en: Fault}
  trip.upper: {sv: "{tc} {value} °C över övre gräns {limit} °C", en: "{tc} {value} °C above its upper limit {limit} °C"}
  trip.lower: {sv: "{tc} {value} °C under undre gräns {limit} °C", en: "{tc} {value} °C below its lower limit {limit} °C"}

  ov.program: {sv: Program, en: Program}
  ov.step: {sv: Steg, en: Step}
  ov.left: {sv: Kvar till mål, en: Left to the goal}
  ov.alarms: {sv: Larm, en: Alarms}

  lib.title: {sv: Programbibliotek, en: Program library}
  lib.new: {sv: Nytt program, en: New program}
  lib.edit: {sv: Redigera, en: Edit}
  lib.shipped: {sv: levererat, en: shipped}
  lib.version: {sv: "version {version}, {user} {when}", en: "version {version}, {user} {when}"}
  lib.steps: {sv: "{n} steg", en: "{n} steps"}
  lib.pending: {sv: "Väntar på stopp: {name} laddas när trumman står still", en: "Waiting for a stop: {name} is loaded once the drum stands still"}
  ed.name: {sv: Namn, en: Name}
  ed.cycles: {sv: Varv i listan, en: Passes}
  ed.count_limit: {sv: Varvgräns, en: Count limit}
  ed.sum: {sv: summan, en: the total}
  ed.add: {sv: "+ Steg", en: "+ Step"}
  ed.remove: {sv: "− Steg", en: "− Step"}
  ed.cancel: {sv: Avbryt, en: Cancel}
  ed.save: {sv: Spara, en: Save}
  ed.save_copy: {sv: Spara som nytt, en: Save as new}
  ed.copy_of: {sv: "{name} (kopia)", en: "{name} (copy)"}
  ed.step_speed: {sv: "Steg {n}, hastighet", en: "Step {n}, speed"}
  ed.step_rotations: {sv: "Steg {n}, varv", en: "Step {n}, rotations"}

  root.init: {sv: Initiering, en: Initialise}
  root.bus: {sv: Bussläge, en: Bus mode}
  root.program: {sv: Program, en: Program}
  root.program_mode: {sv: Programstyrning, en: Program control}
  root.manual: {sv: Manuell, en: Manual}
  root.manual_mode: {sv: "Manuell (ratten)", en: "Manual (the knob)"}
  root.loaded: {sv: Laddat program, en: Loaded program}
  root.drive: {sv: Frekvensomriktare, en: Drive}
  root.mode: {sv: Läge, en: Mode}
  root.command: {sv: Kommando, en: Command}
  root.output_hz: {sv: Utfrekvens, en: Output frequency}
  root.setpoint_hz: {sv: Börvärde, en: Setpoint}
  root.current: {sv: Ström, en: Current}
  root.power: {sv: Effekt, en: Power}
  root.rpm: {sv: Motorvarvtal, en: Motor speed}
  root.hours: {sv: Drifttid, en: Operating time}
  root.comm_fault: {sv: Kommunikationsfel, en: Communication fault}
  root.drive_fault: {sv: Fel i omriktaren, en: Drive fault}
  root.comm_errors: {sv: Fel i rad, en: Errors in a row}
  root.last_status: {sv: senaste, en: last}

  prog.none: {sv: Okänt program, en: Unknown program}
  prog.active: {sv: Programmet kör, en: Program running}
  prog.refused: {sv: Start vägrad, en: Start refused}
  prog.last_stop: {sv: Senaste stopp, en: Last stop}
  prog.steps: {sv: Steg, en: Steps}
  prog.pass: {sv: Varv i listan, en: Pass}
  prog.start: {sv: Start, en: Start}
  prog.stop: {sv: Stopp, en: Stop}
  prog.temperatures: {sv: Temperaturer, en: Temperatures}
  prog.speed: {sv: Hastighet, en: Speed}
  prog.drum_hz: {sv: trumma Hz, en: drum Hz}
  prog.wanted: {sv: Önskad, en: Wanted}
  prog.reached: {sv: Uppnådd, en: Reached}
  prog.rotations: {sv: Varv, en: Rotations}
  prog.rotations_hint: {sv: sedan nollställning / mål, en: since reset / goal}
  prog.remaining: {sv: Kvar, en: Remaining}
  prog.reset: {sv: Nollställ, en: Reset}
  prog.time_left: {sv: Tid till mål, en: Time to goal}

  temp.thermometer: {sv: Termometer, en: Thermometer}
  temp.now: {sv: Aktuell °C, en: Now °C}
  temp.lower: {sv: Undre gräns °C, en: Lower limit °C}
  temp.upper: {sv: Övre gräns °C, en: Upper limit °C}
  temp.active: {sv: Aktiv, en: Active}
  temp.interval: {sv: Intervall, en: Interval}
  temp.fault: {sv: Fel, en: Fault}
  temp.stop: {sv: Temperaturstopp, en: Temperature stop}
  temp.tc_fault: {sv: Termoelementfel, en: Thermocouple fault}
  temp.hint: {sv: "Intervall tänds vid undre gräns + 1 °C; då kan en aktiv termometer stoppa motorn.",
              en: "Interval lights at the lower limit + 1 °C; from then on an active thermometer can stop the motor."}

  cool.limit: {sv: Gräns, en: Limit}
  cool.limit_hint: {sv: "Kylningen slår till när den varmaste termometern är över gränsen.",
                    en: "Cooling engages when the hottest thermometer is above the limit."}
  cool.method: {sv: Metod, en: Method}
  cool.air: {sv: "Luft 24 V DC", en: "Air 24 V DC"}
  cool.limit_field: {sv: Kylgräns, en: Cooling limit}
  cool.fan: {sv: "Fläkt 230 V AC", en: "Fan 230 V AC"}
  cool.system: {sv: "Kylsystem", en: "Cooling"}
  cool.tests: {sv: Test, en: Test}
  cool.test_air: {sv: Test luft, en: Test air}
  cool.test_fan: {sv: Test fläkt, en: Test fan}
  cool.demand: {sv: Kylbehov, en: Cooling demand}
  cool.air_run: {sv: Luftström går, en: Air stream running}
  cool.fan_run: {sv: Fläkt går, en: Fan running}
  cool.valve: {sv: "Luftventil Q0.0", en: "Air valve Q0.0"}
  cool.outlet: {sv: "Fläktuttag Q0.1", en: "Fan outlet Q0.1"}
  cool.motor_fan: {sv: "Motorfläkt Q0.2", en: "Motor fan Q0.2"}
  cool.hottest: {sv: Varmast, en: Hottest}

  vel.preset: {sv: Förval, en: Preset}
  vel.nominal: {sv: Nominell, en: Nominal}
  vel.current: {sv: Nuvarande värde, en: Current value}
  vel.change: {sv: "Ändra", en: "Change"}
  vel.send: {sv: "Skicka till omriktaren", en: "Send to the drive"}
  vel.send_button: {sv: Skicka, en: Send}
  vel.active: {sv: Aktiv, en: Active}
  vel.hint: {sv: "Omriktarens frekvens: 16,1 Hz ger ett trumvarv per sekund, 12 km/h.",
             en: "Drive frequency: 16.1 Hz turns the drum once a second, 12 km/h."}

  trend.hint: {sv: "Peka i diagrammet för att läsa av.", en: "Point into the chart to read the values."}
  trend.speed: {sv: Hastighet, en: Speed}

  alarm.none: {sv: Inga larm, en: No alarms}
  alarm.more: {sv: "+{n} till", en: "+{n} more"}
  alarm.standing: {sv: Stående, en: Standing}
  alarm.history: {sv: Historik, en: History}
  alarm.ack_all: {sv: Kvittera alla, en: Acknowledge all}
  alarm.ack: {sv: Kvittera, en: Acknowledge}
  alarm.acked_short: {sv: kvitterad, en: acknowledged}
  alarm.class: {sv: Klass, en: Class}
  alarm.text: {sv: Larm, en: Alarm}
  alarm.came: {sv: Kom, en: Came}
  alarm.went: {sv: Gick, en: Went}
  alarm.still: {sv: står kvar, en: still active}
  alarm.acked: {sv: Kvitterad, en: Acknowledged}
  alarm.no_ack: {sv: behövs ej, en: not needed}
  alarm.time: {sv: Tid, en: Time}
  alarm.event: {sv: Händelse, en: Event}
  alarm.jump: {sv: "Visa ›", en: "Show ›"}
  alarm.ev_came: {sv: kom, en: came}
  alarm.ev_went: {sv: gick, en: went}
  alarm.ev_ack: {sv: "kvitterad av {user}", en: "acknowledged by {user}"}
  class.fault: {sv: Fel, en: Fault}
  class.warning: {sv: Varning, en: Warning}
  class.info: {sv: Info, en: Info}

  entry.ambiguous: {sv: "”{text}” är tvetydigt (tusental eller decimaler?): skriv {whole} eller {decimal}",
                    en: "“{text}” is ambiguous (thousands or decimals?): type {whole} or {decimal}"}
  entry.not_number: {sv: "”{text}” är inget tal: skriv t.ex. 12,5 (inga mellanslag, tusentalsavgränsare eller enheter)",
                     en: "“{text}” is not a number: type e.g. 12.5 (no spaces, thousands separators or units)"}
  entry.whole: {sv: "Skriv ett heltal", en: "Type a whole number"}
  entry.below: {sv: "{value} är under den lägsta tillåtna, {limit}", en: "{value} is below the lowest allowed, {limit}"}
  entry.above: {sv: "{value} är över den högsta tillåtna, {limit}", en: "{value} is above the highest allowed, {limit}"}
  entry.pair: {sv: "Undre gräns ({lower}) måste vara lägre än övre gräns ({upper})",
               en: "The lower limit ({lower}) must be below the upper limit ({upper})"}
  entry.written: {sv: "{field}: sparat {value}", en: "{field}: saved {value}"}
  entry.tc_lower_1: {sv: Undre gräns T1, en: Lower limit T1}
  entry.tc_lower_2: {sv: Undre gräns T2, en: Lower limit T2}
  entry.tc_lower_3: {sv: Undre gräns T3, en: Lower limit T3}
  entry.tc_lower_4: {sv: Undre gräns T4, en: Lower limit T4}
  entry.tc_upper_1: {sv: Övre gräns T1, en: Upper limit T1}
  entry.tc_upper_2: {sv: Övre gräns T2, en: Upper limit T2}
  entry.tc_upper_3: {sv: Övre gräns T3, en: Upper limit T3}
  entry.tc_upper_4: {sv: Övre gräns T4, en: Upper limit T4}
  entry.tc_active_1: {sv: Aktiv T1, en: Active T1}
  entry.tc_active_2: {sv: Aktiv T2, en: Active T2}
  entry.tc_active_3: {sv: Aktiv T3, en: Active T3}
  entry.tc_active_4: {sv: Aktiv T4, en: Active T4}
  entry.preset_1: {sv: Förval 1, en: Preset 1}
  entry.preset_2: {sv: Förval 2, en: Preset 2}
  entry.preset_3: {sv: Förval 3, en: Preset 3}
  entry.preset_4: {sv: Förval 4, en: Preset 4}
  entry.preset_5: {sv: Förval 5, en: Preset 5}
  entry.preset_6: {sv: Förval 6, en: Preset 6}
  entry.preset_7: {sv: Förval 7, en: Preset 7}

lists:
  Stop_Reason:
    0: {sv: Inget stopp, en: No stop}
    1: {sv: Varvgräns nådd, en: Count limit reached}
    2: {sv: Temperatur utanför intervall, en: Temperature out of its interval}
    3: {sv: Stoppknappen, en: Stop button}
    4: {sv: Termoelementfel, en: Thermocouple fault}
    5: {sv: Kommunikationen bröts, en: Communication lost}
    6: {sv: Skrivning till omriktaren misslyckades, en: A write to the drive failed}
    7: {sv: Omriktaren stannade av sig själv, en: The drive stopped by itself}
  Drive_Stop_Cause:
    0: {sv: Inget, en: None}
    1: {sv: "Rapporterar stopp (utlöst eller stoppad från annat håll)", en: "Reports stopped (tripped, or stopped from elsewhere)"}
    2: {sv: "Lämnade bussläget (lokal styrning)", en: "Left bus mode (local control)"}
    3: {sv: Ingen utfrekvens, en: No output frequency}
  Drive_Mode:
    0: {sv: Okänt, en: Unknown}
    1: {sv: "Manuell (ratten)", en: "Manual (knob)"}
    2: {sv: Auto, en: Auto}
    3: {sv: Buss, en: Bus}
  Drive_Command:
    0: {sv: Stopp, en: Stop}
    0x081: {sv: "Kör, börvärde från plint", en: "Run, setpoint from terminal"}
    0x101: {sv: "Kör, börvärde från bussen", en: "Run, setpoint from the bus"}
  Comm_Last_Status:
    0: {sv: Inget fel, en: No error}
    0x80C8: {sv: "16#80C8 inget svar i tid", en: "16#80C8 no reply in time"}
    0x8200: {sv: "16#8200 porten upptagen", en: "16#8200 port busy"}
    0x8186: {sv: "16#8186 ogiltig stationsadress", en: "16#8186 invalid station address"}
    0x8188: {sv: "16#8188 ogiltigt MODE", en: "16#8188 invalid MODE"}
    0x8189: {sv: "16#8189 ogiltig dataadress", en: "16#8189 invalid data address"}
    0x818A: {sv: "16#818A ogiltig längd", en: "16#818A invalid length"}
    0x818C: {sv: "16#818C ogiltig DATA_PTR", en: "16#818C invalid DATA_PTR"}
    0x8380: {sv: "16#8380 CRC-fel", en: "16#8380 CRC error"}
    0x8381: {sv: "16#8381 okänd funktionskod (undantag 01)", en: "16#8381 function code not supported (exception 01)"}
    0x8382: {sv: "16#8382 fel datalängd (undantag 03)", en: "16#8382 bad data length (exception 03)"}
    0x8383: {sv: "16#8383 fel adress (undantag 02)", en: "16#8383 bad address (exception 02)"}
    0x8384: {sv: "16#8384 omriktaren vägrade (undantag 04)", en: "16#8384 the drive refused (exception 04)"}
    0x8386: {sv: "16#8386 fel funktionskod i svaret", en: "16#8386 wrong function code in the reply"}
    0x8387: {sv: "16#8387 fel slav svarade", en: "16#8387 the wrong slave answered"}
    0x8388: {sv: "16#8388 ekot stämmer inte", en: "16#8388 write echo mismatch"}

info:
  overview:
    sv: >-
      Hela bänken på en blick: vad den gör (kör, stoppar, stoppad, vägrad, fel, ur PLC:ns egna värden), programmet
      och steget, hastigheten mot önskad, vad som är kvar, de fyra temperaturerna mot sina gränser (strecken),
      kylningen och de allvarligaste larmen. Grått är normalt; färg betyder att något är fel.
    en: >-
      The whole bench at a glance: what it does (running, stopping, stopped, refused, fault, from the PLC's own
      values), the program and its step, the speed against the wanted one, what is left, the four temperatures
      against their limits (the marks), the cooling and the most severe alarms. Grey is normal; colour means wrong.
  library:
    sv: >-
      Ett program per knapp: tryck på programmet för att ladda det i PLC:n. Medan trumman går väntar bytet tills
      den stannat. En ingenjör kan redigera (✎), kopiera och spara; varje sparad version behålls med vem och när.
    en: >-
      One program per button: press a program to load it into the PLC. While the drum turns, the change waits until
      it has stopped. An engineer can edit (✎), copy and save; every saved version is kept with who and when.
  editor:
    sv: >-
      Steg (hastighet och varv), varv i listan, varvgräns (tom: summan) och namn. Allt kontrolleras mot gränserna
      innan det sparas; ett fel säger vilket fält. Ett levererat program sparas som en kopia under nytt namn.
    en: >-
      Steps (speed and rotations), passes, count limit (empty: the total) and name. Everything is checked against its
      limits before it is saved; an error names its field. A shipped program is saved as a copy under a new name.
  root:
    sv: >-
      Tryck Initiering först: omriktaren går i bussläge, och först då tar den emot kommandon från PLC:n.
      Välj sedan Program för att köra det laddade testprogrammet, eller Manuell för att köra med omriktarens
      egen ratt (PLC:n övervakar bara). Till höger: vad omriktaren rapporterar.
    en: >-
      Press Initialise first: the drive goes to bus mode, and only then takes commands from the PLC.
      Then choose Program to run the loaded test program, or Manual to run on the drive's own knob
      (the PLC only watches). On the right: what the drive reports.
  program:
    sv: >-
      Det laddade testprogrammet: steget som körs är markerat. Start kräver programstyrning och att inget
      stoppvillkor står kvar. Stopp stoppar alltid. Nollställ räknar varven från noll igen. Tiden till målet
      räknas från återstående varv och önskad trumfrekvens.
    en: >-
      The loaded test program: the step being run is highlighted. Start needs program control and no stop
      condition standing. Stop always stops. Reset counts the rotations from zero again. The time to the goal
      follows from the rotations left and the wanted drum frequency.
  temperature:
    sv: >-
      Per termometer: undre och övre gräns, och om den är aktiv. En aktiv termometer stoppar motorn om
      temperaturen lämnar intervallet, men först sedan den nått undre gräns + 1 °C (lampan Intervall).
      Den undre gränsen måste vara lägre än den övre.
    en: >-
      Per thermometer: lower and upper limit, and whether it is active. An active thermometer stops the motor
      when the temperature leaves its interval, but only after it has reached the lower limit + 1 °C (the
      Interval light). The lower limit must be below the upper one.
  cooling:
    sv: >-
      Gränsen är temperaturen över vilken vald kylning slår till. Metod: luftström (24 V DC ventil) eller
      fläkt (230 V AC uttag). Testknapparna kör luft eller fläkt direkt, för att prova dem.
    en: >-
      The limit is the temperature above which the chosen cooling engages. Method: air stream (24 V DC valve)
      or fan (230 V AC outlet). The test switches run the air or the fan directly, to try them.
  velocity:
    sv: >-
      Omriktaren lagrar sju förvalda frekvenser, en per programhastighet. Skriv ett nytt värde under Ändra
      (det sparas i PLC:n) och tryck Skicka för att skriva det till omriktaren, t.ex. för att komma bort från
      en resonans.
    en: >-
      The drive stores seven preset frequencies, one per program speed. Type a new value under Change (it is
      kept in the PLC) and press Send to write it to the drive, e.g. to move away from a resonance.
  trend:
    sv: >-
      Trumhastighet (vänster axel) och de fyra termometrarna (höger axel), de senaste tio minuterna, på fasta
      skalor: 0–50 km/h och 0–100 °C. Zooma med − och +; peka i diagrammet för att läsa av.
    en: >-
      Drum speed (left axis) and the four thermometers (right axis), the last ten minutes, on fixed scales:
      0–50 km/h and 0–100 °C. Zoom with − and +; point into the chart to read the values.
  alarms:
    sv: >-
      Fel (rött) och varningar (gult) ska kvitteras; de står kvar på raden under menyn tills de både har gått och
      kvitterats. Ett okvitterat fel blinkar. Historiken sparas och finns kvar efter en omstart.
    en: >-
      Faults (red) and warnings (yellow) must be acknowledged; they stay on the line under the menu until they
      have both gone and been acknowledged. An unacknowledged fault blinks. The history is kept across restarts.
