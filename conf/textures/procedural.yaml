# Procedural towel and table texture families. split=train|test|all: disjoint parameter bins
# (see simgen/textures.py); train on split=train, evaluate on split=test.
split: train
resolution: 256
towel_families: {plain_white: 1.0, plain_pastel: 1.0, checkered: 1.0, stripes: 1.0, waffle: 1.0, linen: 1.0}
table_families: {wood: 1.0, tablecloth: 1.0, plain_desk: 1.0, poster: 1.0}
user_image_dir: null             # a folder of images to use as extra textures
user_image_probability: 0.0
