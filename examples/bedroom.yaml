# A double bedroom for a floor of about 4 x 5 m (the photo shows part of it).
version: 1
items:
  - class: bed                    # against a wall by default (headboard)
    color: "#d9d4c7"
  - class: nightstand
    count: 2                      # ids nightstand-1, nightstand-2
    near: bed
  - class: wardrobe
    size: [1.0, 0.6, 2.0]
  - class: rug
    size: [1.6, 1.0, 0.01]
    color: "#a89a86"
  - class: bench
    size: [1.2, 0.4, 0.45]
  - class: plant
    size: [0.4, 0.4, 1.1]
constraints:
  - {type: distance, a: nightstand, b: bed, min: 0.0, max: 0.1}
  - {type: against_wall, subject: nightstand}
  - {type: distance, a: bench, b: bed, min: 0.05, max: 0.3}   # at the foot of the bed
  - {type: face, subject: bench, target: wardrobe, tolerance: 30}
  - {type: away, subject: wardrobe, target: bed, min: 0.8}   # room to open its doors
  - {type: near, subject: rug, target: bed, max: 0.3}
