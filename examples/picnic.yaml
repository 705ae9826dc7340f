# A picnic on open ground (the paper's picnic scene, in small): run it on an outdoor photo with
#   arlayout photo.jpg --furniture examples/picnic.yaml --ground outdoor
items:
  - {class: picnic_table, size: [1.8, 0.8, 0.75]}
  - {class: chair, count: 4, face: picnic_table}
  - {class: bbq_grill, size: [0.6, 0.5, 0.9]}
  - {class: trash_can, size: [0.45, 0.45, 0.8]}
constraints:
  - {type: focal_point, subject: chair, focus: picnic_table, distance: 0.85}
