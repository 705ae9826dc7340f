# symmetry: the subjects' centre of mass on the axis straight in front of the focus.
items:
  - tv_stand
  - {class: armchair, count: 2}
constraints:
  - {type: against_wall, subject: tv_stand}
  - {type: symmetry, subject: armchair, focus: tv_stand}
  - {type: distance, a: armchair-1, b: armchair-2, min: 0.4, max: 0.6}
