# A living room with a reading corner and a dining table, for a floor of about 4.5 x 6 m.
# Floor-standing furniture is laid out by the floor solver; the small objects
# (books, plates, a lamp, cushions) are then put on the furniture by CAPS,
# following pipeline/semantics.yaml (what may rest on what, and how it turns).
version: 1
items:
  - class: sofa
    color: "#5b6b7c"
  - class: coffee_table
    size: [1.0, 0.55, 0.42]
  - class: bookshelf
    id: shelf
  - class: dining_table
    id: table
  - class: armchair
    face: coffee_table
  # "put N objects of class C on surface S": S is an item id or a class (every item of it)
  - {class: book, count: 30, on: shelf}          # upright in rows on the shelf's five boards and its top, spines out
  - {class: plate, count: 8, on: table}
  - {class: book, count: 3, on: coffee_table}
  - {class: cushion, count: 2, on: sofa}          # on its seat
  - {class: vase, on: table}
constraints:
  - {type: distance, a: sofa, b: coffee_table, min: 0.35, max: 0.5}
  - {type: against_wall, subject: shelf}
