# distance: the gap between two footprints between `min` and `max`.
items: [sofa, coffee_table]
constraints:
  - {type: distance, a: sofa, b: coffee_table, min: 0.35, max: 0.5}
