# args: --variant quater
title: t
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: P1, kind: pot, setting: 0.5, input: R }
  - { id: A1, kind: integrator, inputs: [{ from: P1, gain: 1 }] }
variants:
  - name: quarter
    description: pot 1 at a quarter
    change:
      - { id: P1, setting: 0.25 }
