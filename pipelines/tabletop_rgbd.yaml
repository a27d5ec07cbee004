# The tabletop loop pinned to rgb/ + depth/ PNG directories (tabletop.yaml
# itself follows the input; this one refuses anything but an rgbd directory).
extends: tabletop.yaml
name: tabletop_rgbd
source:
  type: rgbd
