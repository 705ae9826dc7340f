# A reading corner with a user mesh: the lounge chair of meshes/lounge_chair.obj
# (written by meshes/make_meshes.py) was modelled with y up and its front along +x,
# so the entry declares those axes; without them an OBJ is read z up, front +y.
version: 1
items:
  - class: lounge_chair           # a custom class: its size is required
    size: [0.6, 0.56, 1.0]        # metres: width, depth, height (the mesh is fitted to it)
    mesh: meshes/lounge_chair.obj
    mesh_front: +x                # the file's axis that is the chair's front
    mesh_up: +y                   # the file's axis that points up
    color: "#6b7f8e"
  - class: floor_lamp
    near: lounge_chair
  - class: side_table
    size: [0.45, 0.45, 0.55]
  - class: bookshelf
  - class: rug
    size: [1.4, 1.0, 0.01]
constraints:
  - {type: distance, a: side_table, b: lounge_chair, min: 0.05, max: 0.3}
  - {type: face, subject: lounge_chair, target: bookshelf, tolerance: 30}
  - {type: near, subject: rug, target: lounge_chair, max: 0.3}
