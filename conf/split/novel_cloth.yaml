# Novel-object subset: unseen cloths on seen backgrounds.
name: novel_cloth
include:
  - cloth: [checkered_rag_small, cotton_napkin]
    background: [green_checkered, white_desk, poster, red_tablecloth]
exclude: []
