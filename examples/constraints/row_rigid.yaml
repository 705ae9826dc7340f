# row with rigid: true (group form): the subjects fixed in a row, moving as one.
items:
  - {class: nightstand, id: left}
  - single_bed
  - {class: nightstand, id: right}
constraints:
  - {type: row, subject: [left, single_bed, right], gap: 0.05, rigid: true}
