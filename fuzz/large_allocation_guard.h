#pragma once
/// @file large_allocation_guard.h
/// @brief The switch of the global operator new that large_allocation_guard.cpp replaces, for
/// the fuzz harnesses and the readers' mutation test (tests/io/mesh_io_fuzz_test.cpp), which
/// link that one file.
#include <cstddef>

namespace tetcast::fuzz {

/// Makes any single allocation over `limitMiB` throw std::bad_alloc (counted and printed at
/// exit) instead of counting as a finding. Third-party readers (OpenVDB) trust length fields
/// the pre-checks cannot see; the adapter turns the bad_alloc into an IoError. The readers'
/// mutation test sets a small limit, so that an absurd allocation fails the test instead of
/// exhausting the machine. 0: off (the default; over 2048 MiB is a finding).
void containLargeAllocations(std::size_t limitMiB);

}  // namespace tetcast::fuzz
