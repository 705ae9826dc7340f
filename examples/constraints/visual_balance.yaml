# visual_balance: the area-weighted centre of the furniture near the centre of the floor.
items: [sofa, armchair, side_table]
constraints:
  - {type: visual_balance}
