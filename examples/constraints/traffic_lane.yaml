# traffic_lane: keep a lane `width` wide free along `vector` (in the origin's frame) from the origin.
# With `side: left` (or right) a subject inside the lane leaves it by that side (looking along it from
# the origin), crossing it if need be, instead of by the nearer side.
items:
  - tv_stand
  - {class: chair, count: 3}
constraints:
  - {type: at, subject: tv_stand, xy: [1.1, -2.3], yaw: 0}
  - {type: traffic_lane, subject: chair, origin: tv_stand, vector: [0, 2.5], width: 0.8}
