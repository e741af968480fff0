# The damped oscillator with `time_scale: 10` written by hand: the gains are
# still those of time scale 1, so the run would be the fast oscillator relabelled.
title: bad input case
machine:
  preset: er1193
elements:
  - id: A1
    kind: integrator
    inputs:
      - { from: P1, gain: 1 }
      - { from: P2, gain: 4 }
    ic: 0.0
    variable: xd
    max: 2.0
    units: m/s
    definition: "V = x'/(2 m/s)"
    equation: "V' = -0.8 V - 2 X"
  - id: A2
    kind: integrator
    inputs:
      - { from: P3, gain: 4 }
    ic: 0.8
    variable: x
    max: 1.0
    units: m
    definition: "X = x/(1 m)"
    equation: "X' = 2 V"
  - id: A3
    kind: inverter
    inputs: [{ from: A1 }]
    variable: "-xd"
    max: 2.0
    units: m/s
    definition: "-V"
  - id: P1
    kind: pot
    number: 1
    setting: 0.8
    input: A1
    definition: "2ζω"
  - id: P2
    kind: pot
    number: 2
    setting: 0.5
    input: A2
    definition: "ω² x_m/x'_m / 4"
  - id: P3
    kind: pot
    number: 3
    setting: 0.5
    input: A3
    definition: "x'_m/x_m / 4"
recorder:
  channels:
    - { signal: A2, label: "x", units: "m", max: 1.0, per_division: 0.2 }
    - { signal: A1, label: "x'", units: "m/s", max: 2.0, per_division: 0.4 }
  plotters:
    # The phase portrait on the X-Y plotter: x' against x, spiralling in.
    - { x: A2, y: A1, name: phase, title: "Damped oscillator: phase portrait" }
run:
  method: rk4
  time_scale: 10
  dt: 0.001
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 10 }
