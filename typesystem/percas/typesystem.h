#pragma once

// Every built-in feature-structure type, for executives and plugins that read
// annotations typed (cas.Select<percas::Plane>(), hypothesis.Find<percas::ShapeLabel>()).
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
