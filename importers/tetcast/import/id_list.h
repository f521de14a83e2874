#pragma once
/// @file id_list.h
/// @brief Element ids for messages: "a, b, c and d", or "a, b, ... (n in all)".
#include <algorithm>
#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

namespace tetcast {

/// Lists up to `limit` ids of `ids` for an error or a note.
template <typename T>
std::string listIds(const std::vector<T>& ids, std::size_t limit = 8) {
    std::ostringstream os;
    const std::size_t shown = std::min(ids.size(), limit);
    for (std::size_t i = 0; i < shown; ++i) {
        if (i > 0) os << (i + 1 == shown && shown == ids.size() ? " and " : ", ");
        os << ids[i];
    }
    if (shown < ids.size()) os << ", ... (" << ids.size() << " in all)";
    return os.str();
}

}  // namespace tetcast
