# The paper's training split: 8 cloths x 4 backgrounds (5,120 images of the real dataset).
name: train
include:
  - cloth: [big_towel, small_towel, checkered_rag_big, checkered_rag_medium, linen_rag, towel_rag, waffle_rag, waffle_rag_stripes]
    background: [green_checkered, white_desk, poster, red_tablecloth]
exclude: []
