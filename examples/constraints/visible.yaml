# visible: the sofa and the TV stand stay at least 90 % unhidden from the camera by the bookshelf and the plant
# (the viewer is the photo's camera; without a camera the constraint asks nothing).
items: [sofa, tv_stand, bookshelf, plant]
constraints:
  - {type: visible, items: [sofa, tv_stand], occluders: [bookshelf, plant], min_fraction: 0.9}
