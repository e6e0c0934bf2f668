// Runtime parameter table, expanded from job_parameters.def.
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "grainflow/api/parameter.hpp"

namespace grainflow::api {
namespace {

template <SpecEnum E>
std::vector<std::string> enum_names() {
  return {EnumTraits<E>::names.begin(), EnumTraits<E>::names.end()};
}

std::vector<Parameter> build_table() {
  std::vector<Parameter> table;
#define GF_GROUP(group, doc)
#define GF_END_GROUP(group)
#define GF_NUMBER(group_, name_, unit_, def, min_, max_, bounds_, physics_, doc_)            \
  table.push_back(Parameter{#group_,                                                         \
                            #name_,                                                          \
                            #group_ "." #name_,                                              \
                            ParameterKind::Number,                                           \
                            unit_,                                                           \
                            min_,                                                            \
                            max_,                                                            \
                            Bounds::bounds_,                                                 \
                            {},                                                              \
                            physics_,                                                        \
                            doc_,                                                            \
                            nlohmann::json(static_cast<double>(def)),                        \
                            [](const JobSpec& s) { return nlohmann::json(s.group_.name_); }, \
                            [](JobSpec& s, const nlohmann::json& v) { s.group_.name_ = v.get<double>(); }});
#define GF_OPTIONAL_NUMBER(group_, name_, unit_, min_, max_, bounds_, physics_, doc_)                       \
  table.push_back(Parameter{                                                                                \
      #group_,                                                                                              \
      #name_,                                                                                               \
      #group_ "." #name_,                                                                                   \
      ParameterKind::OptionalNumber,                                                                        \
      unit_,                                                                                                \
      min_,                                                                                                 \
      max_,                                                                                                 \
      Bounds::bounds_,                                                                                      \
      {},                                                                                                   \
      physics_,                                                                                             \
      doc_,                                                                                                 \
      nlohmann::json(nullptr),                                                                              \
      [](const JobSpec& s) { return s.group_.name_ ? nlohmann::json(*s.group_.name_) : nlohmann::json(); }, \
      [](JobSpec& s, const nlohmann::json& v) {                                                             \
        if (v.is_null())                                                                                    \
          s.group_.name_.reset();                                                                           \
        else                                                                                                \
          s.group_.name_ = v.get<double>();                                                                 \
      }});
#define GF_INTEGER(group_, name_, unit_, def, min_, max_, physics_, doc_)        \
  table.push_back(                                                               \
      Parameter{#group_,                                                         \
                #name_,                                                          \
                #group_ "." #name_,                                              \
                ParameterKind::Integer,                                          \
                unit_,                                                           \
                min_,                                                            \
                max_,                                                            \
                Bounds::Closed,                                                  \
                {},                                                              \
                physics_,                                                        \
                doc_,                                                            \
                nlohmann::json(std::int64_t{def}),                               \
                [](const JobSpec& s) { return nlohmann::json(s.group_.name_); }, \
                [](JobSpec& s, const nlohmann::json& v) { s.group_.name_ = v.get<std::int64_t>(); }});
#define GF_BOOL(group_, name_, def, physics_, doc_)                                          \
  table.push_back(Parameter{#group_,                                                         \
                            #name_,                                                          \
                            #group_ "." #name_,                                              \
                            ParameterKind::Boolean,                                          \
                            "",                                                              \
                            0,                                                               \
                            0,                                                               \
                            Bounds::Closed,                                                  \
                            {},                                                              \
                            physics_,                                                        \
                            doc_,                                                            \
                            nlohmann::json(bool{def}),                                       \
                            [](const JobSpec& s) { return nlohmann::json(s.group_.name_); }, \
                            [](JobSpec& s, const nlohmann::json& v) { s.group_.name_ = v.get<bool>(); }});
#define GF_ENUM(group_, name_, def, allowed_, physics_, doc_)                                            \
  table.push_back(                                                                                       \
      Parameter{#group_, #name_, #group_ "." #name_, ParameterKind::Enum, "", 0, 0, Bounds::Closed,      \
                enum_names<group_##_##name_>(), physics_, doc_, nlohmann::json(std::string(#def)),       \
                [](const JobSpec& s) { return nlohmann::json(std::string(enum_name(s.group_.name_))); }, \
                [](JobSpec& s, const nlohmann::json& v) {                                                \
                  s.group_.name_ = enum_from_name<group_##_##name_>(v.get<std::string>());               \
                }});
#include "grainflow/api/job_parameters.def"
#undef GF_GROUP
#undef GF_END_GROUP
#undef GF_NUMBER
#undef GF_OPTIONAL_NUMBER
#undef GF_INTEGER
#undef GF_BOOL
#undef GF_ENUM
  return table;
}

std::vector<ParameterGroup> build_groups() {
  std::vector<ParameterGroup> groups;
#define GF_GROUP(group, doc) groups.push_back(ParameterGroup{#group, doc});
#define GF_END_GROUP(group)
#define GF_NUMBER(...)
#define GF_OPTIONAL_NUMBER(...)
#define GF_INTEGER(...)
#define GF_BOOL(...)
#define GF_ENUM(...)
#include "grainflow/api/job_parameters.def"
#undef GF_GROUP
#undef GF_END_GROUP
#undef GF_NUMBER
#undef GF_OPTIONAL_NUMBER
#undef GF_INTEGER
#undef GF_BOOL
#undef GF_ENUM
  return groups;
}

// Shortest text that reads back as the same double (std::to_chars round-trip guarantee).
std::string format_number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

std::string with_unit(const std::string& number, std::string_view unit) {
  if (unit.empty() || unit == "1") return number;
  return number + " " + std::string(unit);
}

}  // namespace

std::span<const Parameter> parameters() {
  static const std::vector<Parameter> table = build_table();
  return table;
}

std::span<const ParameterGroup> parameter_groups() {
  static const std::vector<ParameterGroup> groups = build_groups();
  return groups;
}

const Parameter* find_parameter(std::string_view path) {
  for (const auto& p : parameters())
    if (p.path == path) return &p;
  return nullptr;
}

std::string format_value(const nlohmann::json& value, std::string_view unit) {
  if (value.is_number_integer()) return with_unit(std::to_string(value.get<std::int64_t>()), unit);
  if (value.is_number()) return with_unit(format_number(value.get<double>()), unit);
  return value.dump();
}

std::string Parameter::allowed_text() const {
  switch (kind) {
    case ParameterKind::Number:
    case ParameterKind::OptionalNumber: {
      const bool open_min = bounds == Bounds::OpenMin || bounds == Bounds::Open;
      const bool open_max = bounds == Bounds::OpenMax || bounds == Bounds::Open;
      std::string text = std::string(open_min ? "(" : "[") + format_number(min) + ", " + format_number(max) +
                         (open_max ? ")" : "]");
      text = with_unit(text, unit);
      if (kind == ParameterKind::OptionalNumber) text += " or null";
      return text;
    }
    case ParameterKind::Integer:
      return "integer in [" + std::to_string(static_cast<std::int64_t>(min)) + ", " +
             std::to_string(static_cast<std::int64_t>(max)) + "]";
    case ParameterKind::Boolean:
      return "true or false";
    case ParameterKind::Enum: {
      std::string text = "one of ";
      for (std::size_t i = 0; i < allowed.size(); ++i) text += (i ? ", " : "") + allowed[i];
      return text;
    }
  }
  return {};
}

std::string Parameter::check(const nlohmann::json& value) const {
  const auto type_error = [&](std::string_view expected) {
    return value.dump() + " is not " + std::string(expected) + " (allowed: " + allowed_text() + ")";
  };
  switch (kind) {
    case ParameterKind::OptionalNumber:
      if (value.is_null()) return {};
      [[fallthrough]];
    case ParameterKind::Number: {
      if (!value.is_number()) return type_error("a number");
      const double v = value.get<double>();
      const bool open_min = bounds == Bounds::OpenMin || bounds == Bounds::Open;
      const bool open_max = bounds == Bounds::OpenMax || bounds == Bounds::Open;
      const bool below = open_min ? !(v > min) : !(v >= min);
      const bool above = open_max ? !(v < max) : !(v <= max);
      if (!std::isfinite(v) || below || above)
        return format_value(value, unit) + " is outside the allowed range " + allowed_text();
      return {};
    }
    case ParameterKind::Integer: {
      if (!value.is_number()) return type_error("an integer");
      if (value.is_number_float()) {
        const double v = value.get<double>();
        if (!std::isfinite(v) || std::floor(v) != v) return type_error("an integer");
      }
      const double v = value.get<double>();
      if (v < min || v > max)
        return format_value(value, unit) + " is outside the allowed range " + allowed_text();
      return {};
    }
    case ParameterKind::Boolean:
      if (!value.is_boolean()) return type_error("a boolean");
      return {};
    case ParameterKind::Enum: {
      if (!value.is_string()) return type_error("a string");
      const auto s = value.get<std::string>();
      for (const auto& a : allowed)
        if (a == s) return {};
      return "\"" + s + "\" is not allowed (" + allowed_text() + ")";
    }
  }
  return {};
}

bool Parameter::parse_text(std::string_view text, nlohmann::json& value, std::string& reason) const {
  switch (kind) {
    case ParameterKind::OptionalNumber:
      if (text == "null") {
        value = nullptr;
        return true;
      }
      [[fallthrough]];
    case ParameterKind::Number: {
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
        reason = "\"" + std::string(text) + "\" is not a number (allowed: " + allowed_text() + ")";
        return false;
      }
      value = v;
      return true;
    }
    case ParameterKind::Integer: {
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
        reason = "\"" + std::string(text) + "\" is not an integer (allowed: " + allowed_text() + ")";
        return false;
      }
      value = v;
      return true;
    }
    case ParameterKind::Boolean:
      if (text == "true" || text == "1") {
        value = true;
        return true;
      }
      if (text == "false" || text == "0") {
        value = false;
        return true;
      }
      reason = "\"" + std::string(text) + "\" is not a boolean (allowed: true or false)";
      return false;
    case ParameterKind::Enum:
      value = std::string(text);
      return true;
  }
  return false;
}

}  // namespace grainflow::api
