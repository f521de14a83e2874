#pragma once
/// @file
/// @brief totalRankStats: rank 0's sums and maxima over the ranks' gathered statistics.

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace tetcast::mpi::detail {

/// (key in a rank's stats, key in the total)
using KeyPair = std::pair<const char*, const char*>;

struct RankTotals {
    nlohmann::json ranks = nlohmann::json::array();  ///< each rank's stats, in rank order
    nlohmann::json sum = nlohmann::json::object();
};

/// Parses each rank's stats (JSON text, as gathered) and totals them: counts summed (a rank
/// without the key counts 0), byte counts and seconds as their maximum over the ranks.
inline RankTotals totalRankStats(const std::vector<std::string>& all,
                                 std::initializer_list<KeyPair> counts,
                                 std::initializer_list<KeyPair> maxBytes,
                                 std::initializer_list<KeyPair> maxSeconds) {
    RankTotals t;
    for (const auto& [in, out] : counts) t.sum[out] = std::uint64_t(0);
    for (const auto& [in, out] : maxBytes) t.sum[out] = std::uint64_t(0);
    for (const auto& [in, out] : maxSeconds) t.sum[out] = 0.0;
    for (const std::string& text : all) {
        const nlohmann::json j = nlohmann::json::parse(text);
        for (const auto& [in, out] : counts)
            if (j.contains(in))
                t.sum[out] = t.sum[out].get<std::uint64_t>() + j[in].get<std::uint64_t>();
        for (const auto& [in, out] : maxBytes)
            t.sum[out] = std::max(t.sum[out].get<std::uint64_t>(), j[in].get<std::uint64_t>());
        for (const auto& [in, out] : maxSeconds)
            t.sum[out] = std::max(t.sum[out].get<double>(), j[in].get<double>());
        t.ranks.push_back(j);
    }
    return t;
}

}  // namespace tetcast::mpi::detail
