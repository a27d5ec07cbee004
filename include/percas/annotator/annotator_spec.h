#pragma once

#include <functional>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "percas/annotator/annotator.h"
#include "percas/annotator/annotator_instance.h"
#include "percas/annotator/options_visitor.h"

namespace percas {

// Collects what an annotator declares in its static Declare(spec): its
// documentation, contract and parameters. Parameters are declared once: the
// algorithm's Options struct lists them (see options_visitor.h) and the
// adapter binds that struct; the field's initial value is the default.
//
//   static void Declare(AnnotatorSpec<PointCounter>& spec) {
//     spec.Doc("Counts the valid points of the cloud.");
//     spec.Reads(View::kCloud).Writes<PointCount>();
//     spec.Options(&PointCounter::options_);
//   }
//
// A parameter that only the adapter uses (a file to load in Open) can be
// bound to a member with spec.Param.
template <class A>
class AnnotatorSpec {
 public:
  // Assigns a pipeline's values (already checked against the declarations)
  // to a fresh annotator; throws std::invalid_argument when they are invalid
  // together.
  using Assigner = std::function<void(A&, const ParamValues&)>;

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
  // A service of the run the annotator uses (Annotator::memory(), Now()).
  AnnotatorSpec& Uses(Service service) {
    description_.contract.services.push_back(service);
    return *this;
  }
  // Used when an earlier step provides it; the pipeline does not need it.
  AnnotatorSpec& ReadsOptional(View view) {
    description_.contract.optional_views.push_back(view);
    return *this;
  }
  template <class T>
  AnnotatorSpec& ReadsOptional() {
    description_.contract.optional_types.emplace_back(T::kTypeName);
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
  // The domain of a symbolic output is the names of its enum.
  template <NamedEnum E>
  AnnotatorSpec& Domain(std::string feature) {
    std::vector<std::string> values;
    for (const auto name : PercasEnumNames(E{})) values.emplace_back(name);
    return Domain(std::move(feature), std::move(values));
  }

  // A queryable attribute (Contract::Attribute): symbolic, with its
  // domain from the enum E when given, or numeric.
  AnnotatorSpec& Attribute(std::string key, std::string feature, std::string doc) {
    description_.contract.attributes.push_back({std::move(key), std::move(feature), false, std::move(doc)});
    return *this;
  }
  template <NamedEnum E>
  AnnotatorSpec& Attribute(std::string key, std::string feature, std::string doc) {
    Domain<E>(feature);
    return Attribute(std::move(key), std::move(feature), std::move(doc));
  }
  AnnotatorSpec& NumericAttribute(std::string key, std::string feature, std::string doc) {
    description_.contract.attributes.push_back({std::move(key), std::move(feature), true, std::move(doc)});
    return *this;
  }

  // Declares every parameter an Options member lists in its Serialize.
  template <class O>
  AnnotatorSpec& Options(O A::*member) {
    for (auto& decl : DeclareOptions<O>()) description_.params.push_back(std::move(decl));
    assigners_.push_back([member](A& annotator, const ParamValues& values) {
      AssignOptions(values, annotator.*member);
    });
    return *this;
  }

  // Binds one parameter to an adapter member.
  template <class M>
  ParamBuilder Param(std::string name, M A::*member, std::string doc) {
    A prototype{};
    detail::DeclaringVisitor declare(&description_.params);
    auto builder = declare.Param(name, prototype.*member, std::move(doc));
    assigners_.push_back([member, name](A& annotator, const ParamValues& values) {
      detail::AssigningVisitor assign(values);
      assign.Param(name, annotator.*member, {});
    });
    return builder;
  }

  const AnnotatorDescription& description() const noexcept { return description_; }
  AnnotatorDescription TakeDescription() { return std::move(description_); }
  const std::vector<Assigner>& assigners() const noexcept { return assigners_; }

 private:
  AnnotatorDescription description_;
  std::vector<Assigner> assigners_;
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
  Status Open(const Services& services) noexcept override {
    try {
      annotator_->services_ = services;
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
  auto assigners = spec.assigners();
  AnnotatorFactory factory;
  factory.description = spec.TakeDescription();
  factory.create = [assigners](const ParamValues& params,
                               std::string* error) -> std::unique_ptr<AnnotatorInstance> {
    std::unique_ptr<A> annotator;
    try {
      annotator = std::make_unique<A>();
    } catch (...) {
      if (error) *error = "constructing the annotator failed: " + detail::CurrentExceptionMessage();
      return nullptr;
    }
    try {
      for (const auto& assign : assigners) assign(*annotator, params);
      return std::make_unique<detail::GuardedAnnotator<A>>(std::move(annotator));
    } catch (const std::invalid_argument& e) {
      if (error) *error = std::string("invalid parameters: ") + e.what();
      return nullptr;
    } catch (...) {
      if (error) *error = "constructing the annotator failed: " + detail::CurrentExceptionMessage();
      return nullptr;
    }
  };
  return factory;
}

}  // namespace percas
