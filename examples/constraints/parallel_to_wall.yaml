# parallel_to_wall: the sides parallel to the nearest wall (its back or a side faces it, never its front).
items: [dining_table]
constraints:
  - {type: parallel_to_wall, subject: dining_table}
