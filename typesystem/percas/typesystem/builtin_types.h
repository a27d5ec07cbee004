#pragma once

namespace percas {

class Registry;

// Registers the types declared in typesystem/ (called by Registry's constructor).
void RegisterBuiltinTypes(Registry& registry);

}  // namespace percas
