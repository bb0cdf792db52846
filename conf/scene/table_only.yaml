# The towel alone on the table.
defaults:
  - table_clutter
  - _self_
clutter:
  probability: 0.0
