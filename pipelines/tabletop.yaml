# The fast perception loop on a tabletop: supporting planes, object
# hypotheses and their cheap symbolic facts (docs/annotators.md).
# No source type: the input decides (PCD files, or an rgb/ + depth/
# directory). tabletop_semantic.yaml extends it with the semantic-map
# location; `percas run tabletop ...` finds it by name.
name: tabletop
description: Supporting planes, object hypotheses on the table, their colours, boxes, sizes, shapes and features.
steps:
  - annotator: NormalEstimator
    name: normals
  - annotator: PlaneAnnotator
    name: planes
    params:
      min_inliers: 2000
  - annotator: ClusterExtractor
    name: clusters
    params:
      min_points: 100
  # Colour regions of each hypothesis by graph cut; objects of different
  # colours that touch or stand stacked are split where geometry shows a
  # concave crease or a step between the colours (print is not split).
  - annotator: GraphCutColorSegmentation
    name: color_regions
    params:
      split: true
  - annotator: FlatObjectAnnotator
    name: flat_objects
  - annotator: ColorAnnotator
    name: color
  - annotator: PrimitiveShapeAnnotator
    name: footprint
  - annotator: GeometryAnnotator
    name: geometry
  - annotator: SacModelAnnotator
    name: primitives
  - annotator: ShapeAnnotator
    name: shape
  - annotator: FeatureAnnotator
    name: features
  - annotator: GlobalFeatureAnnotator
    name: global_features
  # Which remembered object each hypothesis is; with `percas run --memory`
  # the belief state is kept in (and continued from) that memory.
  - annotator: IdentityResolution
    name: identity
