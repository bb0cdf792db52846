# Stereolabs ZED 2 left camera at HD2K, 2208x1242 (2 um pixels, 2.12 mm lens: ~1060 px).
# Factory calibration files of ZED 2/2i units list [LEFT_CAM_2K] fx = 1064.8-1067.9,
# fy = 1065.1-1068.1, cx ~ 1099-1107, cy ~ 629 (stereolabs SNxxxx.conf); here fx = fy =
# 1065.0 with a centred principal point (what MuJoCo renders): 92.1 x 60.5 deg, the
# rectified pinhole view (the lens's 110 deg is before undistortion). short_side=256: 455x256.
defaults:
  - default
  - _self_
width: 2208
height: 1242
fx: 1065.0
fy: 1065.0
cx: 1103.5
cy: 620.5
