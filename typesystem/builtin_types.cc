#include "percas/typesystem/builtin_types.h"

#include "percas/registry.h"
#include "percas/typesystem/color_labels.h"
#include "percas/typesystem/color_regions.h"
#include "percas/typesystem/color_segmentation.h"
#include "percas/typesystem/footprint.h"
#include "percas/typesystem/global_descriptor.h"
#include "percas/typesystem/identity_aliases.h"
#include "percas/typesystem/identity_candidates.h"
#include "percas/typesystem/image_features.h"
#include "percas/typesystem/model_recognition.h"
#include "percas/typesystem/object_belief.h"
#include "percas/typesystem/object_identity.h"
#include "percas/typesystem/oriented_box.h"
#include "percas/typesystem/plane.h"
#include "percas/typesystem/primitive_fit.h"
#include "percas/typesystem/semantic_location.h"
#include "percas/typesystem/shape_label.h"
#include "percas/typesystem/size_label.h"

namespace percas {

void RegisterBuiltinTypes(Registry& registry) {
  const std::string origin = "libpercas";
  registry.AddType(MakeTypeInfo<Plane>(origin));
  registry.AddType(MakeTypeInfo<OrientedBox>(origin));
  registry.AddType(MakeTypeInfo<ColorLabels>(origin));
  registry.AddType(MakeTypeInfo<ShapeLabel>(origin));
  registry.AddType(MakeTypeInfo<SizeLabel>(origin));
  registry.AddType(MakeTypeInfo<ObjectIdentity>(origin));
  registry.AddType(MakeTypeInfo<Footprint>(origin));
  registry.AddType(MakeTypeInfo<PrimitiveFit>(origin));
  registry.AddType(MakeTypeInfo<ImageFeatures>(origin));
  registry.AddType(MakeTypeInfo<GlobalDescriptor>(origin));
  registry.AddType(MakeTypeInfo<SemanticLocation>(origin));
  registry.AddType(MakeTypeInfo<ObjectBelief>(origin));
  registry.AddType(MakeTypeInfo<ModelRecognition>(origin));
  registry.AddType(MakeTypeInfo<ColorRegions>(origin));
  registry.AddType(MakeTypeInfo<ColorSegmentation>(origin));
  registry.AddType(MakeTypeInfo<IdentityCandidates>(origin));
  registry.AddType(MakeTypeInfo<IdentityAliases>(origin));
}

}  // namespace percas
