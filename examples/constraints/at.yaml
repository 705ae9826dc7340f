# at: pin an item at a floor position and yaw (degrees).
items: [desk, office_chair]
constraints:
  - {type: at, subject: desk, xy: [1.0, -2.0], yaw: 90}
