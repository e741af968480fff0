# An id holding a terminal escape (ESC ] 0 ; … BEL retitles the terminal): refused, and shown escaped.
title: bad input case
machine: { preset: er1193 }
elements:
  - { id: "R\e]0;owned\a", kind: reference, value: 1 }
