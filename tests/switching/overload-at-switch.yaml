title: An amplifier that overloads when a switch changes over
source: "analytic test patch (not from ER-1193): the comparator on 0.5 - t falls at t = 0.5; the switch then passes the reference into a summer of gain 4"
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: Z, kind: pot, setting: 0, input: R }
  - { id: T, kind: timebase, start: 0.5, rate: -1 }
  - { id: K, kind: comparator, inputs: [{ from: T }] }
  - { id: S, kind: switch, control: K, inputs: [{ from: Z }, { from: R }] }
  - { id: A, kind: summer, inputs: [{ from: S, gain: 4 }] }
recorder:
  channels:
    - { signal: A, label: A }
run:
  sample: 0.01
  modes: [{ mode: OP, duration: 1 }]
