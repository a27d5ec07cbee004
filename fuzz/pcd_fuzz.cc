// The PCD reader on hostile files: every encoding (ascii, binary,
// binary_compressed), percas's direct reader and PCL's behind it.
#include "fuzz_support.h"
#include "percas/io/pcd_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  const std::string path = fuzz::WriteScratch("input.pcd", data, size);
  fuzz::RefusedCleanly(path, [&] {
    const PointCloud cloud = ReadPcd(path);
    // What a reader hands on must hold together: one position per point,
    // and colours, when present, one per point as well.
    if (cloud.size() != static_cast<std::size_t>(cloud.width()) * static_cast<std::size_t>(cloud.height()) ||
        (cloud.has_colors() && cloud.colors().size() != cloud.size())) {
      std::fprintf(stderr, "%s: cloud of %zu points for %dx%d\n", path.c_str(), cloud.size(), cloud.width(),
                   cloud.height());
      std::abort();
    }
  });
  fuzz::RefusedCleanly(path, [&] { (void)ReadPcdViewpoint(path); });
  return 0;
}
