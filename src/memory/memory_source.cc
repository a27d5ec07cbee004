#include "percas/memory/memory_source.h"

#include "memory_uri.h"

#include "percas/error.h"

namespace percas {
namespace {

class MemorySource final : public FrameSource {
 public:
  MemorySource(std::unique_ptr<PerceptualMemory> memory, const Registry& registry, std::vector<StoredScene> scenes)
      : memory_(std::move(memory)), registry_(registry), scenes_(std::move(scenes)) {}

  std::size_t size() const override { return scenes_.size(); }
  std::string source_of(std::size_t index) const override {
    return memory_->uri() + "#" + scenes_.at(index).id;
  }
  Cas Read(std::size_t index) const override {
    try {
      DecodedScene scene = LoadScene(*memory_, scenes_.at(index).id, registry_);
      return std::move(scene.cas);
    } catch (const IoError&) {
      throw;
    } catch (const Error& e) {
      throw IoError(source_of(index) + ": " + e.what());
    }
  }

 private:
  std::unique_ptr<PerceptualMemory> memory_;
  const Registry& registry_;
  std::vector<StoredScene> scenes_;
};

}  // namespace

bool IsMemoryUri(const std::string& input) noexcept {
  return input.rfind("sqlite:", 0) == 0 || IsMongoUri(input);
}

std::unique_ptr<FrameSource> OpenMemorySource(const std::string& uri, const Registry& registry,
                                              const SceneQuery& query) {
  auto memory = OpenMemory(uri, MemoryAccess::kReadOnly);
  auto scenes = memory->ListScenes(query);
  if (scenes.empty()) throw IoError(memory->uri() + ": no stored scenes in the requested range");
  return std::make_unique<MemorySource>(std::move(memory), registry, std::move(scenes));
}

}  // namespace percas
