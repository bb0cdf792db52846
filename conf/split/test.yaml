# The paper's test split: everything not in train (2,880 images of the real dataset).
name: test
include:
  - cloth: [checkered_rag_small, cotton_napkin]
  - background: [festive_tablecloth]
exclude: []
