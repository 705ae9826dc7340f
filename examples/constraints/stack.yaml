# stack: one item stands on another (same floor position, on top of it).
items:
  - {class: ottoman, id: base}
  - {class: book, id: book-a}
  - {class: book, id: book-b}
constraints:
  - {type: stack, subject: book-a, target: base}
  - {type: stack, subject: book-b, target: book-a}
