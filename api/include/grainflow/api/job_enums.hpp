#pragma once
// The job spec's enumerated parameters as C++ enums, generated from job_parameters.def: one `enum class
// <group>_<name>` per GF_ENUM (tank_sides, gate_release, ...) whose enumerators are the allowed values in
// their declared order, and EnumTraits<E> with the field's path and the values' names (what the JSON, the
// schema, the CLI and the dashboard show). enum_name(e) and parse_enum<E>(text) convert both ways.
#include <array>
#include <concepts>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace grainflow::api {
namespace enum_detail {

// Number of names in a stringified list "(a, b, c)".
constexpr std::size_t count_names(std::string_view list) {
  std::size_t n = 1;
  for (const char c : list) n += c == ',' ? 1 : 0;
  return n;
}

constexpr std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '(')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == ')')) s.remove_suffix(1);
  return s;
}

// The names of "(a, b, c)" in order.
template <std::size_t N>
constexpr std::array<std::string_view, N> split_names(std::string_view list) {
  std::array<std::string_view, N> out{};
  for (std::size_t k = 0; k < N; ++k) {
    const std::size_t comma = list.find(',');
    out[k] = trim(list.substr(0, comma));
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return out;
}

}  // namespace enum_detail

template <class E>
struct EnumTraits;  // specialised below for every GF_ENUM of job_parameters.def

template <class E>
concept SpecEnum = std::is_enum_v<E> && requires {
  EnumTraits<E>::field;
  EnumTraits<E>::names;
};

#define GF_ENUM_VALUES(...) __VA_ARGS__
#define GF_GROUP(group, doc)
#define GF_END_GROUP(group)
#define GF_NUMBER(...)
#define GF_OPTIONAL_NUMBER(...)
#define GF_INTEGER(...)
#define GF_BOOL(...)
#define GF_ENUM(group, name, def, allowed, physics, doc)                                                  \
  enum class group##_##name{GF_ENUM_VALUES allowed};                                                      \
  template <>                                                                                             \
  struct EnumTraits<group##_##name> {                                                                     \
    static constexpr std::string_view field = #group "." #name;                                           \
    static constexpr auto names = enum_detail::split_names<enum_detail::count_names(#allowed)>(#allowed); \
  };
#include "grainflow/api/job_parameters.def"
#undef GF_GROUP
#undef GF_END_GROUP
#undef GF_NUMBER
#undef GF_OPTIONAL_NUMBER
#undef GF_INTEGER
#undef GF_BOOL
#undef GF_ENUM

// The value's name as it appears in the JSON spec ("periodic", "walls", ...).
template <SpecEnum E>
constexpr std::string_view enum_name(E e) {
  return EnumTraits<E>::names[static_cast<std::size_t>(e)];
}

template <SpecEnum E>
constexpr std::optional<E> parse_enum(std::string_view text) {
  for (std::size_t i = 0; i < EnumTraits<E>::names.size(); ++i)
    if (EnumTraits<E>::names[i] == text) return static_cast<E>(i);
  return std::nullopt;
}

// parse_enum, or std::invalid_argument naming the field and the allowed values.
template <SpecEnum E>
E enum_from_name(std::string_view text) {
  if (const auto e = parse_enum<E>(text)) return *e;
  std::string allowed;
  for (const auto n : EnumTraits<E>::names) allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument(std::string(EnumTraits<E>::field) + ": \"" + std::string(text) +
                              "\" is not one of " + allowed);
}

// JSON by name (nlohmann-json finds these by argument-dependent lookup).
template <class Json, SpecEnum E>
void to_json(Json& j, E e) {
  j = std::string(enum_name(e));
}
template <class Json, SpecEnum E>
void from_json(const Json& j, E& e) {
  e = enum_from_name<E>(j.template get<std::string>());
}

}  // namespace grainflow::api
