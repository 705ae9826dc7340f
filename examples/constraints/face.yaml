# face: turn the subject's front towards the target, within `tolerance` degrees (default 15).
# `weight` (on any soft constraint; default 1) says how much it counts against the others
# where they cannot all be met (walls count 20, overlaps 150).
items: [armchair, tv_stand]
constraints:
  - {type: face, subject: armchair, target: tv_stand, tolerance: 5, weight: 3}
