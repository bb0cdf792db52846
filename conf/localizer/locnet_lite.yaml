# The lite LocNet (frozen): assets/locnet_lite_v1.pt unless checkpoint is set. Its decoder stops
# at half resolution (conf/locnet_lite.yaml), about 2.2x faster than the paper's on a CPU; the
# held-out comparison with locnet_v1 is in docs/model.md ("Localizers").
defaults:
  - locnet
  - _self_

kind: locnet_lite
