# A dining room where the scenario decides where the plates, forks and cups go.
#   arlayout room.jpg --furniture examples/dinner-scenarios.yaml --scenario "before supper"
#   arlayout room.jpg --furniture examples/dinner-scenarios.yaml --scenario "after supper"
# Plates and forks have no `on:`, so CAPS sends them where the scenario's
# parent-class weights say (pipeline/semantics.yaml): before supper mostly to
# the dining table, after supper mostly to the counter. The carafe is put on
# the table in every scenario, and never rests on a plate (it may not be supported
# by other objects: CANBESUPPORTED false).
version: 1
items:
  - {class: dining_table, id: table}
  - {class: chair, count: 4, near: table}
  - {class: counter, size: [2.0, 0.6, 0.9], against_wall: true}   # a kitchen counter (not in the catalogue)
  - {class: sideboard}
  - {class: plate, count: 8}
  - {class: fork, count: 8}
  - {class: cup, count: 4}
  - {class: carafe, on: table}
  - {class: vase, on: sideboard}
semantics:
  scenarios:
    tea time:                     # a scenario of this list's own: cups on the sideboard (all 4)
      # `table` is the class of every table (the counter is one), so it is switched off and the
      # sideboard named alone; without that, the counter took most of the cups
      cup: {table: 0, counter: 0, sideboard: 1}
constraints:
  - {type: face, subject: chair, target: table}
