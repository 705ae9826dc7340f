# The built-in furniture catalogue of arlayout.
#
# One entry per class: the default size in metres as [width, depth, height]
# (width along the object's x, its front faces +y), a default colour, whether
# its back goes against a wall by default, and semantics for the layout solver:
#   large: true              a big piece, placed first
#   surface: true            its top holds small objects (tables, shelves)
#   floor_covering: true     lies flat on the floor; others may stand on it
#   min_clearance_front: m   free floor wanted in front of it (to sit, walk, open doors)
#   min_clearance_back: m    free floor wanted behind it (a dining chair: room to pull it
#                            out; its front goes under the table)
#   aliases: [...]           other names for the class in a furniture list
# Sizes are typical of European and North American retail furniture.

sofa:
  description: three-seat sofa
  size: [2.0, 0.9, 0.85]
  color: "#5b6b7c"
  against_wall: true
  large: true
  min_clearance_front: 0.45
  aliases: [couch, settee]

armchair:
  description: upholstered easy chair
  size: [0.85, 0.85, 0.9]
  color: "#8a6f5a"
  min_clearance_front: 0.45
  aliases: [easy_chair]

chair:
  description: dining chair
  size: [0.45, 0.52, 0.85]
  color: "#7a5230"
  min_clearance_back: 0.6
  aliases: [dining_chair]

dining_table:
  description: table for six
  size: [1.6, 0.9, 0.75]
  color: "#9c7a54"
  large: true
  surface: true
  aliases: [table, kitchen_table]

coffee_table:
  description: low table in front of a sofa
  size: [1.1, 0.6, 0.42]
  color: "#6e4b33"
  surface: true
  aliases: [cocktail_table]

desk:
  description: writing or computer desk
  size: [1.4, 0.7, 0.75]
  color: "#b89b72"
  against_wall: true
  surface: true
  aliases: [writing_desk, computer_desk]

bed:
  description: double bed with headboard (160 x 200 cm mattress)
  size: [1.7, 2.1, 1.0]
  color: "#d9d4c7"
  against_wall: true
  large: true
  min_clearance_front: 0.6
  aliases: [double_bed, queen_bed]

single_bed:
  description: single bed (90 x 200 cm mattress)
  size: [0.97, 2.07, 0.9]
  color: "#d9d4c7"
  against_wall: true
  large: true
  min_clearance_front: 0.6
  aliases: [twin_bed]

bookshelf:
  description: tall open bookcase
  size: [0.8, 0.3, 1.9]
  color: "#c8b59a"
  against_wall: true
  surface: true
  min_clearance_front: 0.7
  aliases: [bookcase, shelf, shelving]

tv_stand:
  description: low media unit
  size: [1.6, 0.42, 0.5]
  color: "#3b3b3b"
  against_wall: true
  surface: true
  min_clearance_front: 0.6
  aliases: [tv_unit, tv_bench, media_console]

plant:
  description: potted floor plant
  size: [0.45, 0.45, 1.2]
  color: "#4f7d3a"
  aliases: [houseplant, potted_plant]

floor_lamp:
  description: standing lamp
  size: [0.35, 0.35, 1.6]
  color: "#e8e1cf"
  aliases: [lamp, standing_lamp]

rug:
  description: area rug
  size: [2.0, 1.4, 0.01]
  color: "#b7a58c"
  floor_covering: true
  aliases: [carpet, area_rug]

side_table:
  description: small table beside a sofa or chair
  size: [0.5, 0.5, 0.55]
  color: "#8b6a4a"
  surface: true
  aliases: [end_table, accent_table]

wardrobe:
  description: two-door wardrobe
  size: [1.0, 0.6, 2.0]
  color: "#efe9dd"
  against_wall: true
  large: true
  min_clearance_front: 0.9
  aliases: [closet, armoire]

nightstand:
  description: bedside table
  size: [0.45, 0.4, 0.55]
  color: "#a07e5c"
  against_wall: true
  surface: true
  min_clearance_front: 0.3
  aliases: [bedside_table, night_table]

dresser:
  description: chest of drawers
  size: [1.2, 0.5, 0.85]
  color: "#a88763"
  against_wall: true
  surface: true
  min_clearance_front: 0.9
  aliases: [chest_of_drawers, chest]

bench:
  description: bench seat without back
  size: [1.2, 0.4, 0.45]
  color: "#8c6a47"
  min_clearance_front: 0.45

office_chair:
  description: swivel desk chair on castors
  size: [0.65, 0.65, 1.05]
  color: "#2f2f33"
  min_clearance_back: 0.6
  aliases: [desk_chair, swivel_chair]

sideboard:
  description: low storage cabinet for a dining room
  size: [1.6, 0.45, 0.8]
  color: "#7d5a3c"
  against_wall: true
  surface: true
  min_clearance_front: 0.8
  aliases: [buffet, credenza]

ottoman:
  description: upholstered footstool
  size: [0.6, 0.6, 0.42]
  color: "#9a8470"
  aliases: [pouf, footstool]

console_table:
  description: narrow table against a wall
  size: [1.2, 0.35, 0.78]
  color: "#6f5843"
  against_wall: true
  surface: true
  min_clearance_front: 0.5
  aliases: [hall_table, sofa_table]

# --- small objects: placed on surfaces (tables, shelves) by CAPS, not on the floor ---
#   small: true              skipped by the floor-level solver; pipeline/semantics.yaml
#                            says what each may rest on
book:
  description: hardback book lying flat
  size: [0.15, 0.22, 0.035]
  color: "#7a2e2a"
  small: true

plate:
  description: dinner plate
  size: [0.26, 0.26, 0.025]
  color: "#f2f0ea"
  small: true

cup:
  description: tea cup
  size: [0.08, 0.08, 0.1]
  color: "#e9e4d8"
  small: true
  aliases: [glass, tumbler]

mug:
  description: coffee mug
  size: [0.09, 0.09, 0.1]
  color: "#3d5a80"
  small: true

fork:
  description: table fork
  size: [0.025, 0.19, 0.01]
  color: "#c0c0c0"
  small: true

knife:
  description: table knife
  size: [0.02, 0.22, 0.01]
  color: "#c8c8c8"
  small: true

carafe:
  description: water carafe
  size: [0.14, 0.14, 0.3]
  color: "#cfe3ea"
  small: true
  aliases: [jug, pitcher]

vase:
  description: flower vase
  size: [0.14, 0.14, 0.3]
  color: "#5c7f8a"
  small: true

table_lamp:
  description: lamp standing on a table or nightstand
  size: [0.3, 0.3, 0.5]
  color: "#efe6cf"
  small: true
  aliases: [desk_lamp, bedside_lamp]

small_plant:
  description: pot plant for a shelf or table
  size: [0.25, 0.25, 0.4]
  color: "#4f7d3a"
  small: true
  aliases: [pot_plant]

laptop:
  description: closed laptop
  size: [0.34, 0.24, 0.02]
  color: "#8d9096"
  small: true

monitor:
  description: computer monitor on its stand
  size: [0.6, 0.2, 0.45]
  color: "#222226"
  small: true
  aliases: [screen]

cushion:
  description: scatter cushion
  size: [0.4, 0.4, 0.15]
  color: "#c9a66b"
  small: true
  aliases: [pillow]
