#pragma once

#include <functional>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "percas/annotator/annotator.h"
#include "percas/annotator/annotator_instance.h"

namespace percas {

// Collects what an annotator declares in its static Declare(spec): its
// documentation, contract and parameters. Parameters are bound to members;
// the member's initial value is the default, so each is declared once.
//
//   static void Declare(AnnotatorSpec<PointCounter>& spec) {
//     spec.Doc("Counts the valid points of the cloud.");
//     spec.Reads(View::kCloud).Writes<PointCount>();
//     spec.Param("min_depth", &PointCounter::min_depth_, "nearest counted depth, m")
//         .Range(0.0, 100.0);
//   }
template <class A>
class AnnotatorSpec {
 public:
  using Setter = std::function<void(A&, const ParamValue&)>;

  class ParamBuilder {
   public:
    explicit ParamBuilder(ParamDecl& decl) : decl_(decl) {}
    ParamBuilder& Range(double min, double max) {
      decl_.min = min;
      decl_.max = max;
      return *this;
    }
    ParamBuilder& Min(double min) {
      decl_.min = min;
      return *this;
    }
    ParamBuilder& Max(double max) {
      decl_.max = max;
      return *this;
    }
    ParamBuilder& OneOf(std::initializer_list<std::string> choices) {
      decl_.choices.assign(choices.begin(), choices.end());
      return *this;
    }

   private:
    ParamDecl& decl_;
  };

  AnnotatorSpec(std::string name, std::string origin) {
    description_.name = std::move(name);
    description_.origin = std::move(origin);
  }

  AnnotatorSpec& Doc(std::string doc) {
    description_.doc = std::move(doc);
    return *this;
  }
  AnnotatorSpec& Reads(View view) {
    description_.contract.reads_views.push_back(view);
    return *this;
  }
  AnnotatorSpec& Writes(View view) {
    description_.contract.writes_views.push_back(view);
    return *this;
  }
  template <class T>
  AnnotatorSpec& Reads() {
    description_.contract.reads_types.emplace_back(T::kTypeName);
    return *this;
  }
  template <class T>
  AnnotatorSpec& Writes() {
    description_.contract.writes_types.emplace_back(T::kTypeName);
    return *this;
  }
  AnnotatorSpec& Domain(std::string feature, std::vector<std::string> values) {
    description_.contract.domains.push_back({std::move(feature), std::move(values)});
    return *this;
  }

  template <class M>
  ParamBuilder Param(std::string name, M A::*member, std::string doc) {
    ParamDecl decl;
    decl.name = name;
    decl.doc = std::move(doc);
    const A prototype{};
    const M& initial = prototype.*member;
    if constexpr (std::is_same_v<M, bool>) {
      decl.type = ParamType::kBool;
      decl.default_value = initial;
    } else if constexpr (std::is_integral_v<M>) {
      decl.type = ParamType::kInt;
      decl.default_value = static_cast<std::int64_t>(initial);
    } else if constexpr (std::is_floating_point_v<M>) {
      decl.type = ParamType::kDouble;
      decl.default_value = static_cast<double>(initial);
    } else if constexpr (std::is_same_v<M, std::string>) {
      decl.type = ParamType::kString;
      decl.default_value = initial;
    } else if constexpr (std::is_same_v<M, std::vector<double>> ||
                         std::is_same_v<M, std::vector<float>>) {
      decl.type = ParamType::kDoubleList;
      decl.default_value = std::vector<double>(initial.begin(), initial.end());
    } else if constexpr (std::is_same_v<M, std::vector<std::string>>) {
      decl.type = ParamType::kStringList;
      decl.default_value = initial;
    } else {
      static_assert(sizeof(M) == 0, "unsupported parameter member type");
    }
    setters_.emplace_back(name, [member](A& annotator, const ParamValue& value) {
      if constexpr (std::is_same_v<M, bool>) {
        annotator.*member = std::get<bool>(value);
      } else if constexpr (std::is_integral_v<M>) {
        annotator.*member = static_cast<M>(std::get<std::int64_t>(value));
      } else if constexpr (std::is_floating_point_v<M>) {
        annotator.*member = static_cast<M>(std::get<double>(value));
      } else if constexpr (std::is_same_v<M, std::vector<float>>) {
        const auto& v = std::get<std::vector<double>>(value);
        annotator.*member = M(v.begin(), v.end());
      } else {
        annotator.*member = std::get<M>(value);
      }
    });
    description_.params.push_back(std::move(decl));
    return ParamBuilder(description_.params.back());
  }

  const AnnotatorDescription& description() const noexcept { return description_; }
  AnnotatorDescription TakeDescription() { return std::move(description_); }
  const std::vector<std::pair<std::string, Setter>>& setters() const noexcept { return setters_; }

 private:
  AnnotatorDescription description_;
  std::vector<std::pair<std::string, Setter>> setters_;
};

namespace detail {

inline std::string CurrentExceptionMessage() noexcept {
  try {
    throw;
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown exception (not derived from std::exception)";
  }
}

// Lives in the plugin's own code (instantiated there by MakeAnnotatorFactory),
// so exceptions are caught before they can leave the plugin.
template <class A>
class GuardedAnnotator final : public AnnotatorInstance {
 public:
  explicit GuardedAnnotator(std::unique_ptr<A> annotator) : annotator_(std::move(annotator)) {}
  Status Open() noexcept override {
    try {
      return annotator_->Open();
    } catch (...) {
      return Status::Error("exception in Open: " + CurrentExceptionMessage());
    }
  }
  Status Process(Cas& cas) noexcept override {
    try {
      return annotator_->Process(cas);
    } catch (...) {
      return Status::Error("exception in Process: " + CurrentExceptionMessage());
    }
  }
  Status Close() noexcept override {
    try {
      annotator_->Close();
      return Status::Ok();
    } catch (...) {
      return Status::Error("exception in Close: " + CurrentExceptionMessage());
    }
  }

 private:
  std::unique_ptr<A> annotator_;
};

}  // namespace detail

template <class A>
AnnotatorFactory MakeAnnotatorFactory(std::string name, std::string origin) {
  static_assert(std::is_base_of_v<Annotator, A>, "annotators derive from percas::Annotator");
  AnnotatorSpec<A> spec(std::move(name), std::move(origin));
  A::Declare(spec);
  auto setters = spec.setters();
  AnnotatorFactory factory;
  factory.description = spec.TakeDescription();
  factory.create = [setters](const ParamValues& params,
                             std::string* error) -> std::unique_ptr<AnnotatorInstance> {
    try {
      auto annotator = std::make_unique<A>();
      for (const auto& [param, set] : setters) {
        auto it = params.find(param);
        if (it != params.end()) set(*annotator, it->second);
      }
      return std::make_unique<detail::GuardedAnnotator<A>>(std::move(annotator));
    } catch (...) {
      if (error) *error = "constructing the annotator failed: " + detail::CurrentExceptionMessage();
      return nullptr;
    }
  };
  return factory;
}

}  // namespace percas
