#include <gtest/gtest.h>

#include <filesystem>

#include "percas/registry.h"
#include "percas/types/type_catalogue.h"
#include "support/test_support.h"

namespace percas {
namespace {

// The checked-in catalogue is the review surface for stored types: any
// change to a built-in or shipped plugin type must update it in the same
// commit (regenerate with: build/bin/percas describe --types > typesystem/catalogue.txt).
TEST(TypeCatalogue, CheckedInCatalogueMatchesTheRegisteredTypes) {
  Registry registry;
  registry.LoadDefaultPlugins();
  const std::string expected = test::ReadTextFile(test::SourceDir() + "/typesystem/catalogue.txt");
  const std::string actual = DescribeTypes(registry.types());
  EXPECT_EQ(actual, expected)
      << "typesystem/catalogue.txt is out of date; regenerate it with\n"
         "  build/bin/percas describe --types > typesystem/catalogue.txt\n"
         "and bump kTypeVersion of every type whose stored features changed.";
}

TEST(TypeCatalogue, CliPrintsTheSameCatalogue) {
  const auto result = test::RunTool("percas", {"describe", "--types"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.out, test::ReadTextFile(test::SourceDir() + "/typesystem/catalogue.txt"));
}

// percas/typesystem.h is the one include for every built-in type.
TEST(TypeCatalogue, UmbrellaHeaderIncludesEveryBuiltInTypeHeader) {
  const std::string umbrella = test::ReadTextFile(test::SourceDir() + "/typesystem/percas/typesystem.h");
  int headers = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourceDir() + "/typesystem/percas/typesystem")) {
    const auto name = entry.path().filename().string();
    if (entry.path().extension() != ".h" || name == "builtin_types.h") continue;
    ++headers;
    EXPECT_NE(umbrella.find("#include \"percas/typesystem/" + name + "\""), std::string::npos) << name;
  }
  EXPECT_GE(headers, 15);
}

// The annotator reference is generated from the declarations, so that the
// docs cannot drift from what `percas describe` says.
TEST(AnnotatorReference, CheckedInReferenceMatchesTheDeclarations) {
  const auto result = test::RunTool("percas", {"describe", "--markdown"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("| [`IdentityResolution`](#IdentityResolution) |"), std::string::npos);
  EXPECT_EQ(result.out, test::ReadTextFile(test::SourceDir() + "/docs/annotator-reference.md"))
      << "docs/annotator-reference.md is out of date; regenerate it with\n"
         "  build/bin/percas describe --markdown > docs/annotator-reference.md";
}

}  // namespace
}  // namespace percas
