# against_wall: the back within `gap` of a wall, facing away from it.
items: [bookshelf]
constraints:
  - {type: against_wall, subject: bookshelf, gap: 5cm}
