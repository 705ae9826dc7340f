# wall_distance: the back between `min` and `max` from a wall (an inequality).
items: [sofa]
constraints:
  - {type: wall_distance, subject: sofa, min: 0.2, max: 0.4}
