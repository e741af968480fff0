# A 1/t_go table written in physical values: 4167 MU at the end.
title: bad input case
machine: { preset: er1193 }
elements:
  - { id: T, kind: timebase, start: 0.1, rate: 0.08 }
  - id: F
    kind: function
    input: T
    table: [[0.1, 10.0], [0.5, 2.0], [0.9, 1.11], [1.0, 4167.0]]
  - { id: S, kind: summer, inputs: [{ from: F }] }
recorder:
  channels: [{ signal: S }]
