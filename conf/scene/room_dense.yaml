# "Room context" shift test set: a smaller table in a smaller, fuller room with more hard
# negatives around the towel (and more of the room in view).
defaults:
  - room
  - _self_
room:
  table_length_range_m: [0.8, 1.1]
  table_width_range_m: [0.6, 0.8]
  wall_distance_range_m: [1.9, 2.4]
  furniture:
    chairs: [2, 5]
    shelves: [1, 3]
    robot_arms: [0, 2]
    side_desks: [1, 2]
    floor_boxes: [1, 4]
    floor_cables: [1, 4]
    wall_boards: [1, 3]
  hard_negatives:
    count_range: [4, 8]
    near_towel_fraction: 0.85
