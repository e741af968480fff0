# A variant whose value is wrong: the validator reports it at the overlay's
# line, not at the element it replaces.
title: t
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: P1, kind: pot, setting: 0.5, input: R }
  - { id: A1, kind: integrator, inputs: [{ from: P1, gain: 1 }] }
variants:
  - name: ok
    description: pot 1 at a quarter
    change:
      - { id: P1, setting: 0.25 }
  - name: too-far
    description: pot 1 past its end stop
    change:
      - { id: P1, setting: 1.25 }
