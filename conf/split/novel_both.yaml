# Novel-object subset: unseen cloths on the unseen background.
name: novel_both
include:
  - cloth: [checkered_rag_small, cotton_napkin]
    background: [festive_tablecloth]
exclude: []
