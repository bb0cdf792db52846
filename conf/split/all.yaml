# Every sample of the dataset (synthetic datasets, quick looks).
name: all
include: []
exclude: []
