# The default pipeline over a directory of rgb/ + depth/ PNG and camera.yaml.
name: default_rgbd
description: Count the valid points of each RGB-D frame.
source:
  type: rgbd
steps:
  - annotator: PointCounter
    name: counter
    params:
      min_depth: 0.2
      max_depth: 8.0
