#pragma once
#include <string>
namespace percas::test {
std::string TempDir(const std::string& name);
}
