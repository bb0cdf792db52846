# Towel, table and room texture families (procedural, plus scikit-image's bundled CC0 photos as
# the 'photo' family). split=train|test|all: disjoint parameter bins and photo files (see
# simgen/textures/__init__.py); train on split=train, evaluate on split=test.
split: train
resolution: 384            # towel texture side (texels); clutter uses half
table_resolution: 640      # tiled table cover: <= 1.5 px per texel at the 0.8 m repeat and the closest camera
room_resolution: 512       # TextureSource.floor/wall/paper/book
towel_families: {plain_white: 2.0, plain_pastel: 0.5, checkered: 1.5, stripes: 1.5, waffle: 2.0, linen: 1.0,
                 printed: 0.5}
table_families: {wood: 1.0, tablecloth: 1.5, plain_desk: 1.0, poster: 1.0, photo: 1.0}
floor_families: {floor_planks: 1.0, floor_tiles: 1.0, floor_carpet: 1.0, floor_concrete: 1.0, photo: 1.5}
wall_families: {wall_paint: 2.0, wall_stripes: 1.0, wall_pattern: 1.0, wall_brick: 1.0, photo: 1.0}
paper_families: {paper_printed: 2.0, paper_ruled: 1.0, photo: 0.5}
book_families: {book_cover: 2.0, photo: 1.0}
hem_probability: 0.8       # towels with a hemmed border
logo_probability: 0.25     # towels with a printed logo and word
tag_probability: 0.35      # towels with a hanging loop or a sewn label at one corner (simgen/towel_tag.py)
user_image_dir: null       # a folder of images to use as extra textures
user_image_probability: 0.0
