# near: a footprint within `max` of another.
items: [armchair, side_table]
constraints:
  - {type: near, subject: side_table, target: armchair, max: 0.2}
