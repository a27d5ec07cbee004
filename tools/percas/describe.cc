#include <iostream>

#include "commands.h"
#include "percas/error.h"
#include "percas/pipeline/pipeline_loader.h"
#include "percas/types/type_catalogue.h"

namespace percas::cli {
namespace {

std::string Range(const ParamDecl& p) {
  std::string out;
  if (p.min || p.max) {
    out += " in [" + (p.min ? FormatParamValue(*p.min) : std::string("-inf")) + ", " +
           (p.max ? FormatParamValue(*p.max) : std::string("inf")) + "]";
  }
  if (!p.choices.empty()) {
    out += " one of {";
    for (std::size_t i = 0; i < p.choices.size(); ++i) out += (i ? ", " : "") + p.choices[i];
    out += "}";
  }
  return out;
}

template <class List, class Fn>
std::string JoinMapped(const List& list, Fn fn) {
  std::string out;
  for (const auto& item : list) out += (out.empty() ? "" : ", ") + std::string(fn(item));
  return out.empty() ? "-" : out;
}

}  // namespace

int DescribeAnnotators(const Registry& registry) {
  const auto annotators = registry.annotators();
  if (annotators.empty()) {
    std::cout << "no annotators registered (searched:";
    for (const auto& d : Registry::DefaultPluginDirs()) std::cout << " " << d;
    std::cout << ")\n";
    return kExitOk;
  }
  for (const auto* a : annotators) {
    const auto dot = a->doc.find(". ");
    std::cout << a->name << "  " << (dot == std::string::npos ? a->doc : a->doc.substr(0, dot + 1))
              << "\n";
  }
  return kExitOk;
}

int DescribeTypes(const Registry& registry) {
  std::cout << percas::DescribeTypes(registry.types());
  return kExitOk;
}

int DescribeAnnotator(const Registry& registry, const std::string& name) {
  const auto& d = registry.GetAnnotator(name).description;
  std::vector<std::string> reads, writes;
  for (auto v : d.contract.reads_views) reads.emplace_back(EnumName(v));
  for (const auto& t : d.contract.reads_types) reads.push_back(t);
  for (auto v : d.contract.writes_views) writes.emplace_back(EnumName(v));
  for (const auto& t : d.contract.writes_types) writes.push_back(t);
  const auto same = [](const std::string& s) { return s; };
  std::cout << d.name << "\n  " << d.doc << "\n  plugin: " << d.origin << "\n"
            << "reads:  " << JoinMapped(reads, same) << "\n"
            << "writes: " << JoinMapped(writes, same) << "\n";
  for (const auto& domain : d.contract.domains) {
    std::cout << "domain: " << domain.feature << " in {" << JoinMapped(domain.values, same) << "}\n";
  }
  std::cout << "parameters:" << (d.params.empty() ? " none" : "") << "\n";
  for (const auto& p : d.params) {
    std::cout << "  " << p.name << ": " << ParamTypeName(p.type) << " = "
              << FormatParamValue(p.default_value) << Range(p) << "\n      " << p.doc << "\n";
  }
  return kExitOk;
}

int Validate(const Registry& registry, const std::vector<std::string>& files) {
  int rc = kExitOk;
  for (const auto& file : files) {
    try {
      const auto config = LoadPipeline(file, registry);
      std::cout << file << ": ok (" << config.steps.size() << " steps, " << config.source.type
                << " source)\n";
    } catch (const Error& e) {
      std::cerr << e.what() << "\n";
      rc = kExitInvalid;
    }
  }
  return rc;
}

}  // namespace percas::cli
