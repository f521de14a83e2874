#pragma once
/// @file test_dirs.h
/// @brief Scratch folders for tests that write files, and what is in them.
#include <set>
#include <string>

namespace tetcast::test {

/// root/group/<current test's name>, emptied and created.
std::string freshTestDir(const std::string& root, const std::string& group);

/// Names of the entries of `dir`.
std::set<std::string> listDir(const std::string& dir);

}  // namespace tetcast::test
