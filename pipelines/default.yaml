# The smallest pipeline: checks that frames hold enough measurements. The
# perception loop itself is tabletop.yaml.
name: default
description: Count the valid points of each frame and drop nearly empty frames.
source:
  type: pcd
  on_error: skip
steps:
  - annotator: PointCounter
    name: counter
    params:
      min_depth: 0.2
      max_depth: 8.0
      min_valid_fraction: 0.05
