# The default CAPS semantic database (synth/caps/semantics.py documents every field).
# Units: metres; size_m = (width, depth, height), width along the object's x;
# orientation offsets are degrees counter-clockwise relative to the supporting object's yaw.
# A user's file (or the furniture YAML's `semantics:` section) may add classes and
# override any field; `parents` and `orientation` merge entry by entry.

classes:
  # --- abstract classes ---------------------------------------------------------
  object:
    abstract: true
    can_support: true
    can_be_supported: true
  floor:
    can_be_supported: false
  furniture:
    abstract: true
    is_a: object
    parents: {floor: 1}
    can_be_supported: false
  surface:            # anything with a usable top
    abstract: true
    is_a: furniture
    surfaces: [{kind: top, inset_m: 0.01}]
  shelf:
    abstract: true
    is_a: furniture
  seating:
    abstract: true
    is_a: furniture
  small_object:
    abstract: true
    is_a: object
    parents: {surface: 1}
    orientation:
      object: {offsets_deg: [0, 90, 180, 270], jitter_deg: 15}

  # --- furniture (the catalogue) -------------------------------------------------
  table:         {is_a: surface, size_m: [1.2, 0.8, 0.75]}
  dining_table:  {is_a: table, size_m: [1.6, 0.9, 0.75]}
  coffee_table:  {is_a: table, size_m: [1.0, 0.55, 0.42]}
  side_table:    {is_a: table, size_m: [0.5, 0.5, 0.55]}
  desk:          {is_a: surface, size_m: [1.4, 0.7, 0.74]}
  counter:       {is_a: surface, size_m: [2.0, 0.6, 0.9]}
  nightstand:    {is_a: surface, size_m: [0.45, 0.4, 0.55]}
  sideboard:     {is_a: surface, size_m: [1.6, 0.45, 0.85]}
  dresser:       {is_a: surface, size_m: [1.2, 0.5, 0.9]}
  tv_stand:      {is_a: surface, size_m: [1.5, 0.4, 0.5]}
  bookshelf:
    is_a: shelf
    size_m: [0.9, 0.3, 1.8]
    surfaces:
      - {kind: shelves, count: 5, bottom_m: 0.08, board_m: 0.02, inset_m: 0.03}   # inside its 2.5 cm sides
      - {kind: top, inset_m: 0.01}
  wall_shelf:
    is_a: shelf
    size_m: [0.8, 0.25, 0.3]
    surfaces: [{kind: shelves, count: 1, bottom_m: 0.0, board_m: 0.02, inset_m: 0.01}]
  chair:         {is_a: seating, size_m: [0.45, 0.5, 0.9]}
  stool:         {is_a: seating, size_m: [0.35, 0.35, 0.65], surfaces: [{kind: top}]}
  sofa:
    is_a: seating
    size_m: [2.0, 0.9, 0.85]
    surfaces: [{kind: top, z_m: 0.45, inset_m: 0.1, front_frac: 0.8}]
  armchair:
    is_a: seating
    size_m: [0.85, 0.85, 0.85]
    surfaces: [{kind: top, z_m: 0.45, inset_m: 0.1, front_frac: 0.8}]
  bed:
    is_a: furniture
    size_m: [1.6, 2.0, 0.55]
    surfaces: [{kind: top, inset_m: 0.05}]
  wardrobe:      {is_a: furniture, size_m: [1.0, 0.6, 2.0]}
  rug:           {is_a: furniture, size_m: [2.0, 1.4, 0.01]}

  # --- small objects ---------------------------------------------------------------
  book:
    is_a: small_object
    size_m: [0.15, 0.22, 0.035]
    parents: {shelf: 4, table: 1, desk: 1, nightstand: 1, coffee_table: 1}
    orientation:
      # on a shelf: upright side by side, spine (-x) out and head (+y) up; lying in piles only where the rows are full
      shelf: {offsets_deg: [0, 180], jitter_deg: 5, row: {front: -x, up: +y, gap_m: 0.002}}
  plate:
    is_a: small_object
    size_m: [0.26, 0.26, 0.025]
    footprint: circle
    parents: {surface: 0, table: 1, counter: 1}
    orientation: {object: free}
    can_support: false          # only its children, plates (stacked centred); never a vase
    children: [plate]
    centred_on: [plate]
  cup:
    is_a: small_object
    size_m: [0.08, 0.08, 0.1]
    footprint: circle
    can_support: false
    parents: {table: 1, desk: 1, counter: 1, sideboard: 0.5}
    orientation: {object: free}
  mug:           {is_a: cup, size_m: [0.09, 0.09, 0.1]}
  fork:
    is_a: small_object
    size_m: [0.025, 0.19, 0.01]
    can_support: false
    parents: {surface: 0, table: 1, counter: 1}
    orientation: {object: {offsets_deg: [0], jitter_deg: 8}}
  knife:         {is_a: fork, size_m: [0.02, 0.22, 0.01]}
  carafe:
    is_a: small_object
    size_m: [0.14, 0.14, 0.3]
    footprint: circle
    can_support: false
    can_be_supported: false
    parents: {table: 1, counter: 1, sideboard: 1}
    orientation: {object: free}
  vase:
    is_a: small_object
    size_m: [0.14, 0.14, 0.3]
    footprint: circle
    can_support: false
    orientation: {object: free}
  lamp:
    is_a: small_object
    size_m: [0.3, 0.3, 0.5]
    footprint: circle
    can_support: false
    parents: {surface: 0, desk: 1, nightstand: 2, side_table: 2, sideboard: 1, dresser: 1}
    orientation: {object: free}
  floor_lamp:
    is_a: object
    size_m: [0.4, 0.4, 1.6]
    footprint: circle
    can_support: false
    can_be_supported: false
    parents: {floor: 1}
    orientation: {object: free}
  plant:
    is_a: small_object
    size_m: [0.25, 0.25, 0.4]
    footprint: circle
    can_support: false
    parents: {shelf: 1, floor: 0.5}
    orientation: {object: free}
  table_lamp:    {is_a: lamp}             # the catalogue's name (its `lamp` is the floor lamp)
  small_plant:   {is_a: plant}            # the catalogue's `plant` stands on the floor
  laptop:
    is_a: small_object
    size_m: [0.34, 0.24, 0.02]
    can_support: false
    parents: {surface: 0, desk: 3, table: 1, coffee_table: 1}
    orientation: {object: {offsets_deg: [0], jitter_deg: 10}}
  monitor:
    is_a: small_object
    size_m: [0.6, 0.2, 0.45]
    can_support: false
    can_be_supported: false
    parents: {surface: 0, desk: 1}
    orientation: {object: {offsets_deg: [0], jitter_deg: 3}}
  cushion:
    is_a: small_object
    size_m: [0.4, 0.4, 0.15]
    parents: {surface: 0, seating: 3, bed: 2}
    orientation: {object: {offsets_deg: [0], jitter_deg: 15}}

scenarios:
  before supper:
    plate: {table: 0, dining_table: 0.8, counter: 0.2}
    fork: {table: 0, dining_table: 0.9, counter: 0.1}
  after supper:
    plate: {table: 0, dining_table: 0.25, counter: 0.75}
    fork: {table: 0, dining_table: 0.2, counter: 0.8}
  reading:
    book: {shelf: 1, table: 1, desk: 2, nightstand: 3, coffee_table: 3}
