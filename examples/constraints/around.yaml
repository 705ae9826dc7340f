# around (group form): a rigid group of chairs evenly round a table, facing it.
items:
  - dining_table
  - {class: chair, count: 4}
constraints:
  - {type: around, subject: chair, target: dining_table, gap: 0.05}
