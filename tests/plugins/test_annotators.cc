// Annotators that exist to exercise the framework: exceptions, policies and
// contracts. Built as the test plugin percas_test_annotators.so.
#include <stdexcept>
#include <string>

#include "percas/annotator/annotator_spec.h"
#include "percas/plugin.h"

namespace percas::test {

struct Marker : FeatureStructureOf<Marker> {
  static constexpr std::string_view kTypeName = "test.Marker";
  static constexpr int kTypeVersion = 1;
  static constexpr std::string_view kTypeDoc = "Which step saw the frame.";
  std::string step;
  void Serialize(FeatureVisitor& v) { v("step", step, "step name"); }
};

// Throws from Process on one frame (or all), to check the plugin boundary.
class Thrower final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<Thrower>& spec) {
    spec.Doc("Throws std::runtime_error on the given frame (-1: every frame).");
    spec.Writes<Marker>();
    spec.Param("throw_on_frame", &Thrower::throw_on_frame_, "frame index to throw on").Min(-1);
    spec.Param("fail_open", &Thrower::fail_open_, "fail in Open instead");
    spec.Param("mode", &Thrower::mode_, "what to do on that frame").OneOf({"throw", "error", "drop", "non_std"});
  }
  Status Open() override {
    if (fail_open_) throw std::runtime_error("cannot open the device");
    return Status::Ok();
  }
  Status Process(Cas& cas) override {
    if (throw_on_frame_ == -1 || static_cast<std::int64_t>(cas.frame_index()) == throw_on_frame_) {
      if (mode_ == "throw") throw std::runtime_error("boom on purpose");
      if (mode_ == "non_std") throw 42;
      if (mode_ == "error") return Status::Error("refused on purpose");
      return Status::DropFrame("dropped on purpose");
    }
    Marker m;
    m.step = cas.producer();
    cas.Annotate(std::move(m), 0.5f);
    return Status::Ok();
  }

 private:
  std::int64_t throw_on_frame_ = -1;
  bool fail_open_ = false;
  std::string mode_ = "throw";
};

// Records that it ran, to see which steps ran after a failure.
class Recorder final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<Recorder>& spec) {
    spec.Doc("Adds a test.Marker to the scene.");
    spec.Writes<Marker>();
    spec.Param("label", &Recorder::label_, "ignored text");
    spec.Param("weights", &Recorder::weights_, "ignored numbers").Range(0.0, 1.0);
    spec.Param("tags", &Recorder::tags_, "ignored names");
    spec.Param("enabled", &Recorder::enabled_, "ignored flag");
  }
  Status Process(Cas& cas) override {
    Marker m;
    m.step = cas.producer();
    cas.Annotate(std::move(m));
    return Status::Ok();
  }

 private:
  std::string label_ = "x";
  std::vector<double> weights_{0.5};
  std::vector<std::string> tags_;
  bool enabled_ = true;
};

class NeedsNormals final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<NeedsNormals>& spec) {
    spec.Doc("Reads normals.");
    spec.Reads(View::kNormals);
  }
  Status Process(Cas&) override { return Status::Ok(); }
};

class MakesNormals final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<MakesNormals>& spec) {
    spec.Doc("Writes normals (all +z).");
    spec.Reads(View::kCloud).Writes(View::kNormals);
  }
  Status Process(Cas& cas) override {
    for (auto& n : cas.RequireCloud().EnableNormals()) n = Eigen::Vector3f::UnitZ();
    return Status::Ok();
  }
};

class NeedsMarker final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<NeedsMarker>& spec) {
    spec.Doc("Reads test.Marker.");
    spec.Reads<Marker>();
  }
  Status Process(Cas&) override { return Status::Ok(); }
};

// Writes a test.Marker its contract does not declare (contract checks).
class UndeclaredWriter final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<UndeclaredWriter>& spec) {
    spec.Doc("Writes test.Marker without declaring it.");
    spec.Reads(View::kCloud);
  }
  Status Process(Cas& cas) override {
    Marker marker;
    marker.step = "undeclared";
    cas.Annotate(marker);
    return Status::Ok();
  }
};

// Reads test.Marker (or, with view: true, the camera pose) without
// declaring it (contract checks).
class UndeclaredReader final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<UndeclaredReader>& spec) {
    spec.Doc("Reads test.Marker, or the camera pose, without declaring it.");
    spec.Reads(View::kCloud);
    spec.Param("view", &UndeclaredReader::view_, "read the camera pose view instead of test.Marker");
  }
  Status Process(Cas& cas) override {
    if (view_) {
      (void)cas.camera_to_world();
    } else {
      (void)cas.Select<Marker>();
    }
    return Status::Ok();
  }

 private:
  bool view_ = false;
};

// Says which services it was lent: "clock=<ns> memory=<0|1>". It declares
// the clock only.
class ServiceProbe final : public Annotator {
 public:
  static void Declare(AnnotatorSpec<ServiceProbe>& spec) {
    spec.Doc("Reports the services it was lent in a test.Marker.");
    spec.Uses(Service::kClock).Writes<Marker>();
  }
  Status Process(Cas& cas) override {
    Marker marker;
    marker.step = "clock=" + std::to_string(Now()) + " memory=" + (memory() ? "1" : "0");
    cas.Annotate(marker);
    return Status::Ok();
  }
};

PERCAS_REGISTER_TYPE(Marker);
PERCAS_REGISTER_ANNOTATOR(Thrower, "Thrower");
PERCAS_REGISTER_ANNOTATOR(Recorder, "Recorder");
PERCAS_REGISTER_ANNOTATOR(NeedsNormals, "NeedsNormals");
PERCAS_REGISTER_ANNOTATOR(MakesNormals, "MakesNormals");
PERCAS_REGISTER_ANNOTATOR(NeedsMarker, "NeedsMarker");
PERCAS_REGISTER_ANNOTATOR(UndeclaredWriter, "UndeclaredWriter");
PERCAS_REGISTER_ANNOTATOR(UndeclaredReader, "UndeclaredReader");
PERCAS_REGISTER_ANNOTATOR(ServiceProbe, "ServiceProbe");

}  // namespace percas::test
