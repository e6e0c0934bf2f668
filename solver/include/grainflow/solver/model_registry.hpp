#pragma once
// A compile-time registry of interchangeable models of one kind (the normal parts of the contact law, the
// drag laws): ModelRegistry<Enum, Model...> maps the enumerator at position i to the i-th model type, each
// with a static kName. The choice is made once, outside the loops: visit(m, f) calls f(Model{}) for the model
// of m, so the code f instantiates is compiled for each model, with no call through a pointer per grain or
// per pair.
#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

namespace grainflow {

template <class Enum, class... Models>
struct ModelRegistry {
  static constexpr std::size_t size = sizeof...(Models);
  static constexpr std::array<std::string_view, size> names{Models::kName...};

  static constexpr std::string_view name(Enum m) {
    const auto i = static_cast<std::size_t>(m);
    return i < size ? names[i] : std::string_view("unknown");
  }

  static constexpr std::optional<Enum> parse(std::string_view text) {
    for (std::size_t i = 0; i < size; ++i)
      if (names[i] == text) return static_cast<Enum>(i);
    return std::nullopt;
  }

  // f(Model{}) for the model of m; every model's f must return the same type.
  template <class F>
  static decltype(auto) visit(Enum m, F&& f) {
    return visit_from<0>(static_cast<std::size_t>(m), std::forward<F>(f));
  }

 private:
  template <std::size_t I, class F>
  static decltype(auto) visit_from(std::size_t i, F&& f) {
    using Model = std::tuple_element_t<I, std::tuple<Models...>>;
    if constexpr (I + 1 == size) {
      if (i != I) throw std::invalid_argument("no model with index " + std::to_string(i));
      return std::forward<F>(f)(Model{});
    } else {
      if (i == I) return std::forward<F>(f)(Model{});
      return visit_from<I + 1>(i, std::forward<F>(f));
    }
  }
};

}  // namespace grainflow
