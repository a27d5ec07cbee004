// The JSON lines percas render reads back (a finished run's output, which a
// user may have edited, truncated or concatenated) on hostile input.
#include "fuzz_support.h"
#include "percas/frame_json.h"
#include "percas/registry.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  static const Registry registry;  // the built-in types
  const std::string line(reinterpret_cast<const char*>(data), size);
  PointCloud cloud(8, 6);
  Cas cas;
  cas.cloud() = cloud;
  // A mask of the cloud's grid whose values point past the line's objects too.
  Image mask(8, 6, PixelFormat::kMono16);
  auto* px = reinterpret_cast<std::uint16_t*>(mask.data());
  for (int i = 0; i < 48; ++i) px[i] = static_cast<std::uint16_t>(i % 5);
  fuzz::RefusedCleanly("", [&] { (void)RestoreFrameJson(line, registry, size % 2 ? &mask : nullptr, cas); });
  return 0;
}
