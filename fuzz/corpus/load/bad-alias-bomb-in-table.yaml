title: bomb in a function table
machine: { preset: er1193 }
elements:
  - id: F
    kind: function
    input: F
    table: &a0 [[0, 0], [1, 1]]
  - id: G
    kind: function
    input: F
    table: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]
  - id: G2
    kind: function
    input: F
    table: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]
  - id: G3
    kind: function
    input: F
    table: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]
  - id: G4
    kind: function
    input: F
    table: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]
  - id: G5
    kind: function
    input: F
    table: &a5 [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]
  - id: G6
    kind: function
    input: F
    table: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]
  - id: G7
    kind: function
    input: F
    table: &a7 [*a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6]
  - id: G8
    kind: function
    input: F
    table: &a8 [*a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7]
  - id: G9
    kind: function
    input: F
    table: &a9 [*a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8]
  - id: H
    kind: function
    input: F
    table: *a9
