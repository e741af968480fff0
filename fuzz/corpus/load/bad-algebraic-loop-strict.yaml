# args: --strict
title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: A1, kind: summer, inputs: [{ from: R }, { from: P1, gain: 4 }] }
  - { id: P1, kind: pot, setting: 0.5, input: A1 }
recorder:
  channels: [{ signal: A1 }]
