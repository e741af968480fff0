title: A track-and-hold with no comparator to drive it
machine: { preset: er1193 }
elements:
  - { id: T, kind: timebase }
  - { id: H, kind: track_hold, input: T }
recorder:
  channels: [{ signal: H }]
