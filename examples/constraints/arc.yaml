# arc (group form): the subjects along a circular arc, in list order.
items:
  - {class: chair, count: 5}
constraints:
  - {type: arc, subject: chair, radius: 2.0, gap: 0.1}
