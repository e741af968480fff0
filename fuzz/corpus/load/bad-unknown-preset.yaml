title: bad input case
machine: { preset: eai-231 }
elements:
  - { id: R, kind: reference, value: 1 }
recorder:
  channels: [{ signal: R }]
