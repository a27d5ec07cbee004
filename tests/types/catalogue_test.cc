#include <gtest/gtest.h>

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

}  // namespace
}  // namespace percas
