#include <tetcast/render/render_options.h>

#include <tetcast/core/error.h>

namespace tetcast {

TraversalMethod parseMethod(const std::string& text) {
    if (text == "bunyk") return TraversalMethod::Bunyk;
    if (text == "vf") return TraversalMethod::Vf;
    if (text == "index") return TraversalMethod::Index;
    if (text == "group") return TraversalMethod::Group;
    if (text == "lanes") return TraversalMethod::Lanes;
    fail<ValueError>("unknown method '", text, "' (expected bunyk, vf, index, group or lanes)");
}

const char* methodName(TraversalMethod m) {
    switch (m) {
        case TraversalMethod::Bunyk:
            return "bunyk";
        case TraversalMethod::Vf:
            return "vf";
        case TraversalMethod::Index:
            return "index";
        case TraversalMethod::Group:
            return "group";
        case TraversalMethod::Lanes:
            return "lanes";
    }
    return "?";
}

}  // namespace tetcast
