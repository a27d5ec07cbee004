// The RGB-D directory source on hostile files: a colour PNG, a depth PNG,
// camera.yaml and poses.txt (the input's four parts, fuzz_support.h).
#include <filesystem>

#include "fuzz_support.h"
#include "percas/cas/cas.h"
#include "percas/io/rgbd_source.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace percas;
  const auto parts = fuzz::SplitParts(data, size, 4);
  // The directory is reused (made once); each input overwrites its files.
  static const std::string dir = [] {
    const std::string d = fuzz::FreshScratchSubdir("rgbd");
    std::filesystem::create_directories(d + "/rgb");
    std::filesystem::create_directories(d + "/depth");
    return d;
  }();
  const char* names[] = {"rgb/0.png", "depth/0.png", "camera.yaml", "poses.txt"};
  for (std::size_t i = 0; i < 4; ++i) {
    // An empty poses part stands for "no poses file", as most recordings have.
    if (i == 3 && parts[i].empty()) {
      std::filesystem::remove(dir + "/poses.txt");
      continue;
    }
    fuzz::WriteScratch(std::string("rgbd/") + names[i], parts[i]);
  }
  // The error names the directory or a file in it.
  fuzz::RefusedCleanly(dir, [&] {
    const RgbdSource source(dir);
    for (std::size_t i = 0; i < source.size(); ++i) {
      const Cas cas = source.Read(i);
      const auto& k = source.intrinsics();
      if (!cas.cloud() || cas.cloud()->width() != k.width || cas.cloud()->height() != k.height) {
        std::fprintf(stderr, "rgbd: cloud %dx%d for a %dx%d camera\n", cas.cloud() ? cas.cloud()->width() : 0, cas.cloud() ? cas.cloud()->height() : 0,
                     k.width, k.height);
        std::abort();
      }
    }
  });
  return 0;
}
