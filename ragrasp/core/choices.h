#pragma once
// The names users write for the values of an enum (in a config, on the command line, in a report). Each
// enum has one table of them, declared beside the enum as
//   constexpr std::array<Choice<E>, N> choice_names(E) { return {{{E::kA, "a"}, {E::kB, "b"}}}; }
// and every lookup goes through that table: name_of, choice_list and parse_choice below find it by
// argument-dependent lookup.
#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ragrasp {

template <typename E>
struct Choice {
  E value;
  const char* name;
};

// The name of `value` in its table.
template <typename E>
const char* name_of(E value) {
  for (const Choice<E>& c : choice_names(value))
    if (c.value == value) return c.name;
  throw std::logic_error("an enum value without a name in its choice table");
}

// The names in table order, as a sentence: "last, central or nearest".
template <typename E>
std::string choice_list() {
  const auto table = choice_names(E{});
  std::string out;
  for (std::size_t i = 0; i < table.size(); ++i)
    out += std::string(i == 0 ? "" : i + 1 == table.size() ? " or " : ", ") + table[i].name;
  return out;
}

template <typename E>
bool is_choice(std::string_view name) {
  for (const Choice<E>& c : choice_names(E{}))
    if (name == c.name) return true;
  return false;
}

// The value named `name`. Throws std::invalid_argument "unknown <what> '<name>' (allowed: a, b or c)".
template <typename E>
E parse_choice(std::string_view name, std::string_view what) {
  for (const Choice<E>& c : choice_names(E{}))
    if (name == c.name) return c.value;
  throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(name) +
                              "' (allowed: " + choice_list<E>() + ")");
}

}  // namespace ragrasp
