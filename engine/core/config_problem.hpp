// A setting a module cannot run with, as its config's validate() reports it.
#pragma once

#include <string>

namespace seampos::engine {

struct ConfigProblem {
    std::string field;  // dotted path of the field from the struct validated, e.g. "locator.max_references"
    std::string why;    // one sentence a user can act on

    // The same problem seen from the struct that holds this one as `member`.
    ConfigProblem within(const std::string& member) const { return {member + "." + field, why}; }
};

}  // namespace seampos::engine
