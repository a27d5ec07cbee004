# Re-analysis of stored frames: adds an ESF shape descriptor to every
# remembered hypothesis, stored as a layer beside each scene.
#   percas run pipelines/replay_esf.yaml --input sqlite:mem.db --memory sqlite:mem.db
name: replay_esf
description: ESF global descriptors for the hypotheses of stored scenes.
source:
  type: memory
steps:
  # Stored scenes keep no normals (a derived view); the descriptor's
  # contract reads them, so they are rebuilt first.
  - annotator: NormalEstimator
    name: normals
  - annotator: GlobalFeatureAnnotator
    name: esf
    params:
      method: esf
