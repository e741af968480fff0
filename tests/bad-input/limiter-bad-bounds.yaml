title: A limiter whose bounds are the wrong way round
machine: { preset: er1193 }
elements:
  - { id: T, kind: timebase }
  - id: L
    kind: limiter
    bounds: [0.5, -0.5]
    inputs: [{ from: T }]
recorder:
  channels: [{ signal: L }]
