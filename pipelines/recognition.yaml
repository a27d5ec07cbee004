# Model-based recognition (PSORR): which library model each tabletop
# object is, and its 6-DoF pose.
#   percas model add models.psorr box box.obj
#   percas run pipelines/recognition.yaml --set psorr.library=models.psorr --input scene.pcd
name: recognition
description: Tabletop segmentation, then PSORR recognition of library models with their poses.
source:
  type: pcd
steps:
  - annotator: NormalEstimator
    name: normals
  - annotator: PlaneAnnotator
    name: planes
  - annotator: ClusterExtractor
    name: clusters
    # Workpieces have concave inner corners (an L-bracket's, a flange's):
    # recognition matches whole objects, so they are not split there.
    params:
      split_concave: false
  - annotator: PsorrAnnotator
    name: psorr
    params:
      library: ""
