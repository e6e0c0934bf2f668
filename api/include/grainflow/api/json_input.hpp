#pragma once
// Reading JSON that comes from outside (request bodies, spec files): the one parser every reader of
// untrusted JSON calls. Beyond the grammar it bounds what the rest of the code would otherwise have to
// survive: the nesting depth (recursive walks over the document, error messages that quote it, and the
// destructor stay shallow) and numbers outside the double range (1e400 would become infinity and print
// as null).
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace grainflow::api {

struct JsonInputLimits {
  // Arrays and objects nested deeper than this are refused. A job spec nests 3 levels ({"spec": {group:
  // {field}}}); 64 leaves room for any honest document.
  int max_depth = 64;
};

class JsonInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Parses `text` as one JSON document. Throws JsonInputError with a message that says what is wrong and
// where (the parser's byte offset), naming the limit when a limit was hit.
nlohmann::json parse_json_input(std::string_view text, const JsonInputLimits& limits = {});

}  // namespace grainflow::api
