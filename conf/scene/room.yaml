# A finite table with legs in a furnished room (simgen/room.py), hard negatives on the table
# around the towel, and the usual clutter. The table is offset so the towel lands anywhere
# on it; the room is closed (walls, ceiling), so no view leaves a pixel without depth.
defaults:
  - table_clutter
  - _self_
room:
  enabled: true
  table_length_range_m: [0.8, 1.8]
  table_width_range_m: [0.6, 1.2]
  table_height_range_m: [0.70, 0.80]
  table_top_thickness_range_m: [0.018, 0.045]
  towel_edge_margin_m: 0.05         # towel half-diagonal + this from every table edge at the drop
  wall_distance_range_m: [1.9, 3.2] # per wall, from the towel's drop point
  ceiling_height_range_m: [2.7, 3.2]
  floor_texture_repeat_range_m: [0.6, 1.6]
  wall_texture_repeat_range_m: [0.8, 2.0]
  texture_resolution: 256           # floor, wall, paper, book; null = textures.room_resolution (costs ~2.5x)
  furniture:                        # inclusive count ranges; static and visual only
    chairs: [0, 4]
    shelves: [0, 2]
    robot_arms: [0, 1]
    side_desks: [0, 1]
    floor_boxes: [0, 3]
    floor_cables: [0, 2]
    wall_boards: [0, 2]
    doors: [0, 1]
  hard_negatives:                   # static table-top objects, placed on free table after settling
    count_range: [0, 6]
    kind_weights: {book: 1.0, paper: 1.5, box: 1.0, tray: 0.5, tape: 1.0, keyboard: 0.4, monitor: 0.15, cable: 0.4}
    towel_clearance_m: 0.03
    near_towel_fraction: 0.7
    max_tries: 40
