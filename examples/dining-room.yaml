# A dining room for a floor of about 4 x 5 m (the photo shows part of it).
version: 1
items:
  - class: dining_table
    id: table
    size: [1.6, 0.9, 0.75]
    color: "#9c7a54"
  - class: chair
    count: 6                      # ids chair-1 ... chair-6
    color: [0.36, 0.24, 0.15]
    face: table
  - class: sideboard
    size: [1.6, 0.45, 0.8]
  - class: bar_cart               # a custom class: not in the catalogue, so it gives its size
    size: [70cm, 45cm, 85cm]
    color: "#b08d57"
    near: sideboard
  - class: plant
  - class: rug
    size: [2.4, 1.7, 0.01]
constraints:
  - {type: near, subject: chair, target: table, max: 0.15}
  - {type: distance, a: sideboard, b: table, min: 0.9, max: 1.5}
  - {type: against_wall, subject: bar_cart}
  - {type: near, subject: rug, target: table, max: 0.05}
  - {type: away, subject: plant, target: table, min: 1.0}
