#pragma once
// Reading a YAML mapping key by key with errors that name the file and the key (the config reader's,
// ragrasp/core/config.h, and camera.yaml's, ragrasp/core/grasp_pose.h). Every error is a ConfigError
// "<file>: key '<dotted.key>' <problem>"; a key that no reader asked for is an unknown key.
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "ragrasp/core/choices.h"
#include "ragrasp/core/config.h"

namespace ragrasp {

// Whether a value read is allowed; an empty Check allows every value.
template <typename T>
using Check = std::function<bool(const T&)>;

template <typename T>
Check<T> positive() {
  return [](const T& v) { return v > 0; };
}

template <typename T>
Check<T> non_negative() {
  return [](const T& v) { return v >= 0; };
}

// The top-level mapping of a YAML text that `parse` parses (an empty text: an empty mapping). Throws
// ConfigError naming `origin` when it is not valid YAML, not a mapping, or holds a key twice in any mapping.
YAML::Node parse_mapping(const std::function<YAML::Node()>& parse, const std::string& origin);

// Reads the keys of one mapping, remembering which were read so that the rest can be reported by finish().
// A visitor of a schema (config.cpp's): kReads says that the walk fills the fields.
class Section {
 public:
  static constexpr bool kReads = true;

  // `node` may be undefined or null (`key:` with nothing under it): then every key is absent. `prefix` is
  // the dotted path of the mapping ("" at the top level).
  Section(const YAML::Node& node, std::string file, std::string prefix);

  // Sets `value` when the key is present; leaves it as it is otherwise.
  template <typename T>
  void value(const std::string& key, T& value, const Check<T>& valid, const std::string& allowed) {
    known_.insert(key);
    const YAML::Node item = get(key);
    if (!item.IsDefined()) return;
    try {
      value = item.as<T>();
    } catch (const YAML::Exception&) {
      fail(path(key), fmt::format("has the wrong type: expected {}", type_name<T>()));
    }
    // .inf and .nan are YAML numbers, but no key means them, and a written config could not be read back (a list's
    // check says so itself).
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail(path(key), "is not a finite number");
    }
    if (valid && !valid(value)) fail(path(key), "is not allowed: " + allowed);
  }

  // As above; an absent key leaves `value` empty.
  template <typename T>
  void value(const std::string& key, std::optional<T>& value, const Check<T>& valid, const std::string& allowed) {
    known_.insert(key);
    if (!get(key).IsDefined()) return;
    T read{};
    this->value(key, read, valid, allowed);
    value = read;
  }

  // An enum, by its names (ragrasp/core/choices.h).
  template <typename E>
  void choice(const std::string& key, E& value) {
    std::string name = name_of(value);
    this->value<std::string>(
        key, name, [](const std::string& n) { return is_choice<E>(n); }, choice_list<E>());
    value = parse_choice<E>(name, key);
  }

  // A list of distinct values of an enum, by their names ([] is allowed: none).
  template <typename E>
  void choices(const std::string& key, std::vector<E>& values) {
    known_.insert(key);
    const YAML::Node item = get(key);
    if (!item.IsDefined()) return;
    if (!item.IsSequence())
      fail(path(key), "has the wrong type: expected a list, each entry one of " + choice_list<E>());
    std::vector<E> read;
    for (const YAML::Node& entry : item) {
      const std::string name = entry.IsScalar() ? entry.Scalar() : std::string();
      if (!is_choice<E>(name))
        fail(path(key), fmt::format("holds '{}', which is not allowed: {}", name, choice_list<E>()));
      const E value = parse_choice<E>(name, key);
      if (std::find(read.begin(), read.end(), value) != read.end())
        fail(path(key), fmt::format("holds '{}' twice", name));
      read.push_back(value);
    }
    values = read;
  }

  // A nested mapping, read by visit; its unknown keys are reported when visit returns.
  void section(const std::string& key, const std::function<void(Section&)>& visit);

  // Every key that was not read is unknown.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

  // The dotted path of a key of this mapping.
  std::string path(const std::string& key) const;

 private:
  template <typename T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, std::string>)
      return "a string";
    else if constexpr (std::is_floating_point_v<T>)
      return "a number";
    else if constexpr (std::is_same_v<T, bool>)
      return "true or false";
    else if constexpr (std::is_same_v<T, std::vector<double>>)
      return "a list of numbers";
    else if constexpr (std::is_same_v<T, ImageSize>)
      return "a side N or [width, height]";
    else
      return "an integer";
  }

  YAML::Node get(const std::string& key) const;

  YAML::Node node_;
  bool present_;
  std::string file_, prefix_;
  std::set<std::string> known_;
};

}  // namespace ragrasp
