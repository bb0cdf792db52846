# Novel-object subset: seen cloths on the unseen background.
name: novel_background
include:
  - cloth: [big_towel, small_towel, checkered_rag_big, checkered_rag_medium, linen_rag, towel_rag, waffle_rag, waffle_rag_stripes]
    background: [festive_tablecloth]
exclude: []
