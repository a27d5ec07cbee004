# The tabletop loop plus each hypothesis' place in a semantic map. The map
# is per site, so it is given on the command line:
#   percas run tabletop_semantic --input DIR --set location.map=MAP.yaml
# (`percas synth` writes one per scene under semantic_maps/).
extends: tabletop.yaml
name: tabletop_semantic
steps:
  - annotator: SemanticLocationAnnotator
    name: location
    after: identity
    params:
      map: ""
