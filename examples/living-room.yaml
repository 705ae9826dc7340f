# A living room for a floor of about 4 x 5 m (the photo shows part of it).
# Sizes are metres (width, depth, height); leave them out to use the catalogue's.
version: 1
items:
  - class: sofa
    color: "#5b6b7c"
  - class: rug
    size: [2.0, 1.4, 0.01]
  - class: coffee_table
    size: [1.0, 0.55, 0.42]
  - class: tv_stand
    id: tv
  - class: armchair
    color: "#8a6f5a"
    face: coffee_table            # shortcut for {type: face, subject: armchair, target: coffee_table}
  - class: side_table
    near: sofa
  - class: floor_lamp
    near: armchair
  - class: plant
    away: tv                      # keep it out of the line of sight
constraints:
  - {type: face, subject: sofa, target: tv}
  - {type: distance, a: sofa, b: tv, min: 1.8, max: 2.8}
  - {type: distance, a: sofa, b: coffee_table, min: 0.35, max: 0.5}
  - {type: near, subject: rug, target: coffee_table, max: 0.1}
  - {type: distance, a: armchair, b: sofa, min: 0.3, max: 1.0}
  - {type: against_wall, subject: plant, gap: 10cm}
