# face: turn the subject's front towards the target.
items: [armchair, tv_stand]
constraints:
  - {type: face, subject: armchair, target: tv_stand}
