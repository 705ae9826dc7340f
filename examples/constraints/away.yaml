# away: a footprint at least `min` from another.
items: [tv_stand, plant]
constraints:
  - {type: away, subject: plant, target: tv_stand, min: 1.5}
