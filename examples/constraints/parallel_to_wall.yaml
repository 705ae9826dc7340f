# parallel_to_wall: the sides parallel to the nearest wall (any side may face it).
items: [dining_table]
constraints:
  - {type: parallel_to_wall, subject: dining_table}
