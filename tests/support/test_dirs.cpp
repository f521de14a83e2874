#include "support/test_dirs.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace tetcast::test {

std::string freshTestDir(const std::string& root, const std::string& group) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir = fs::path(root) / group / (info ? info->name() : "no_test");
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir.string();
}

std::set<std::string> listDir(const std::string& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

}  // namespace tetcast::test
