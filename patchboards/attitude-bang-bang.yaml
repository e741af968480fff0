# patchboards/attitude-bang-bang.yaml: a bang-bang (relay) attitude loop, a
# DEMONSTRATION of the switching elements. It is not from ER-1193 and
# reproduces no figure of it; it is the textbook on-off reaction-jet loop an
# analog machine of the period would be patched for.
#
# A rigid vehicle, theta'' = u, whose jets give a fixed angular acceleration
# |u| = a = 2 deg/s^2, fired by a relay on the switching function
# sigma = theta + sat(tau theta'), tau = 0.5 s, with a rate gyro channel that
# saturates at 2 deg (a limiter) and a relay band of +-0.2 deg (hysteresis):
#   u = -a while sigma > +0.2 deg, +a while sigma < -0.2 deg.
# From theta = 8 deg at rest the jets bring the vehicle onto the switching
# line theta = -tau theta', slide along it (one reversal after another), and
# end in the small limit cycle that the relay band leaves around zero.
# A track-and-hold keeps the attitude at each reversal to the negative jet.
#
# Scaling: 1 MU = 10 deg and 10 deg/s, so a = 0.2 MU/s per MU of time and
# the band is 0.02 MU.  theta' = omega, omega' = -S, S = +-0.2 from the switch.
# docs/switching.md walks through the loop.
title: Bang-bang attitude loop (relay with rate feedback; a demonstration)
source: "demonstration patch, not from ER-1193: an on-off reaction-jet attitude loop with rate feedback (docs/switching.md)"
notes: "Comparator K drives the jet switch S; limiter L is the saturating rate channel; track-and-hold H samples theta at each reversal."
machine:
  preset: er1193
elements:
  - { id: R, kind: reference, value: 1, definition: "+1 reference (the jet supply)" }
  - { id: PA, kind: pot, number: 1, setting: 0.2, input: R, definition: "a = 2 deg/s^2 = 0.2 MU/s" }
  - { id: NA, kind: inverter, inputs: [{ from: PA }], definition: "-a" }
  - id: K
    kind: comparator
    hysteresis: 0.02
    inputs: [{ from: TH }, { from: L }]
    definition: "relay on sigma = theta + sat(tau omega), band +-0.2 deg"
    equation: "sigma = theta + sat(tau theta')"
  - id: S
    kind: switch
    control: K
    inputs: [{ from: PA }, { from: NA }]
    definition: "jet command: +a into the rate integrator (u = -a) while K = +1"
    equation: "theta'' = u"
  - id: W
    kind: integrator
    inputs: [{ from: S }]
    ic: 0.0
    variable: omega
    max: 10.0
    units: deg/s
    definition: "omega = theta'"
    equation: "omega' = -S = u"
  - { id: WN, kind: inverter, inputs: [{ from: W }], definition: "-omega" }
  - id: TH
    kind: integrator
    inputs: [{ from: WN }]
    ic: 0.8
    variable: theta
    max: 10.0
    units: deg
    definition: "attitude"
    equation: "theta' = omega"
  - { id: PT, kind: pot, number: 2, setting: 0.5, input: WN, definition: "tau = 0.5 s" }
  - id: L
    kind: limiter
    inputs: [{ from: PT }]
    bounds: [-0.2, 0.2]
    variable: rate term
    max: 10.0
    units: deg
    definition: "sat(tau omega) at +-2 deg (the rate gyro channel)"
  - id: H
    kind: track_hold
    input: TH
    control: K
    variable: theta at reversal
    max: 10.0
    units: deg
    definition: "theta when the jets last reversed to negative"
recorder:
  channels:
    - { signal: TH, label: theta }
    - { signal: W, label: omega }
    - { signal: S, label: jet command, units: MU }
    - { signal: H, label: theta at reversal }
  plotters:
    - { x: TH, y: W, name: phase-plane, title: "Bang-bang attitude loop: phase plane" }
run:
  method: dopri5
  rtol: 1.0e-9
  atol: 1.0e-11
  dt: 0.001
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 40 }
