# focal_point: the subjects gather at `distance` around the focus and face it.
items:
  - tv_stand
  - {class: armchair, count: 2}
constraints:
  - {type: against_wall, subject: tv_stand}
  - {type: focal_point, subject: armchair, focus: tv_stand, distance: 1.8, tolerance: 0.2}
