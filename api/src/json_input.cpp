#include "grainflow/api/json_input.hpp"

#include <cmath>

namespace grainflow::api {
namespace {

// Thrown from the parser callback to stop at the first bound that is crossed (the callback runs before the
// deeper level is built, so memory stays bounded as well).
struct LimitHit {
  std::string message;
};

}  // namespace

nlohmann::json parse_json_input(std::string_view text, const JsonInputLimits& limits) {
  using nlohmann::json;
  const auto callback = [&limits](int depth, json::parse_event_t event, json& parsed) {
    // `depth` counts the containers that enclose the one being opened, so the new one sits at depth + 1.
    if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
        depth + 1 > limits.max_depth)
      throw LimitHit{"arrays and objects nest deeper than the limit of " + std::to_string(limits.max_depth) +
                     " levels"};
    if (event == json::parse_event_t::value && parsed.is_number_float() &&
        !std::isfinite(parsed.get<double>()))
      throw LimitHit{"a number is outside the range of a double (about +-1.8e308)"};
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), callback);
  } catch (const LimitHit& hit) {
    throw JsonInputError(hit.message);
  } catch (const json::parse_error& e) {
    throw JsonInputError(e.what());
  } catch (const json::out_of_range& e) {
    // 406: the lexer's own check for a number that overflows a double (1e400).
    if (e.id == 406) throw JsonInputError("a number is outside the range of a double (about +-1.8e308)");
    throw JsonInputError(e.what());
  } catch (const json::exception& e) {
    throw JsonInputError(e.what());
  }
}

}  // namespace grainflow::api
