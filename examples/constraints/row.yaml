# row (group form): the subjects along a line segment, in list order, free to slide along it.
items:
  - {class: chair, count: 4}
constraints:
  - {type: row, subject: chair, gap: 0.1}
