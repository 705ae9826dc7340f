# heat_point: the centre of mass of the subjects at a floor point.
items:
  - {class: chair, count: 2}
constraints:
  - {type: heat_point, subject: chair, xy: [0.5, -2.0]}
