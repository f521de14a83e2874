#include <tetcast/render/detail/strict_json.h>

#include <set>
#include <vector>

#include <tetcast/core/error.h>

namespace tetcast {

using nlohmann::json;

json parseStrictJson(const std::string& text, const std::string& source) {
    // One key set per open object; arrays open none, so the stack follows objects only.
    std::vector<std::set<std::string>> keys;
    std::string duplicate;
    auto onEvent = [&](int, json::parse_event_t event, json& parsed) {
        switch (event) {
            case json::parse_event_t::object_start:
                keys.emplace_back();
                break;
            case json::parse_event_t::object_end:
                if (!keys.empty()) keys.pop_back();
                break;
            case json::parse_event_t::key:
                if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second &&
                    duplicate.empty())
                    duplicate = parsed.get<std::string>();
                break;
            default:
                break;
        }
        return true;
    };
    json j;
    try {
        j = json::parse(text, onEvent);
    } catch (const json::exception& e) {
        // parse_error, and out_of_range for numbers such as 1e400.
        fail<ValueError>(source, ": not valid JSON: ", e.what());
    }
    if (!duplicate.empty())
        fail<ValueError>(source, ": duplicate key '", duplicate,
                         "' (each key may appear once per object)");
    return j;
}

std::int64_t strictJsonInteger(const json& v, std::int64_t lo, std::int64_t hi,
                               const std::string& source, const std::string& what) {
    if (v.is_number_unsigned()) {
        const std::uint64_t u = v.get<std::uint64_t>();
        if (hi >= 0 && u <= std::uint64_t(hi) && std::int64_t(u) >= lo) return std::int64_t(u);
        fail<ValueError>(source, ": ", what, ": ", u, " is outside ", lo, "..", hi);
    }
    if (v.is_number_integer()) {
        const std::int64_t i = v.get<std::int64_t>();
        if (i >= lo && i <= hi) return i;
        fail<ValueError>(source, ": ", what, ": ", i, " is outside ", lo, "..", hi);
    }
    if (v.is_number_float())
        fail<ValueError>(source, ": ", what, ": must be an integer in ", lo, "..", hi, ", got ",
                         v.get<double>());
    fail<ValueError>(source, ": ", what, ": must be an integer");
}

}  // namespace tetcast
