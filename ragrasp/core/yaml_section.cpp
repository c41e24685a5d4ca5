#include "ragrasp/core/yaml_section.h"

#include <sstream>

namespace ragrasp {

namespace {

// A key that a mapping holds twice is an error: YAML leaves it undefined which one counts.
void check_unique_keys(const YAML::Node& node, const std::string& file, const std::string& prefix) {
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar())
      throw ConfigError(fmt::format("{}: a key {} is not a name (a list or mapping used as a key)", file,
                                    prefix.empty() ? "at the top level" : "under '" + prefix + "'"));
    const auto key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (!seen.insert(key).second) throw ConfigError(fmt::format("{}: key '{}' appears twice", file, path));
    check_unique_keys(kv.second, file, path);
  }
}

}  // namespace

YAML::Node parse_mapping(const std::function<YAML::Node()>& parse, const std::string& origin) {
  YAML::Node node;
  try {
    node = parse();
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", origin, e.what()));
  }
  if (node.IsNull()) node = YAML::Node(YAML::NodeType::Map);
  if (!node.IsMap()) throw ConfigError(fmt::format("{}: the top level must be a mapping", origin));
  check_unique_keys(node, origin, "");
  return node;
}

Section::Section(const YAML::Node& node, std::string file, std::string prefix)
    : node_(node),
      present_(node.IsDefined() && !node.IsNull()),  // `key:` with nothing under it = absent
      file_(std::move(file)),
      prefix_(std::move(prefix)) {
  if (present_ && !node_.IsMap()) fail(prefix_.empty() ? "top level" : prefix_, "must be a mapping");
}

void Section::section(const std::string& key, const std::function<void(Section&)>& visit) {
  known_.insert(key);
  Section child(present_ ? get(key) : YAML::Node(YAML::NodeType::Undefined), file_, path(key));
  visit(child);
  child.finish();
}

void Section::finish() const {
  if (!present_) return;
  for (const auto& kv : node_) {
    const auto key = kv.first.as<std::string>();
    if (!known_.count(key)) {
      std::ostringstream allowed;
      for (const auto& k : known_) allowed << (allowed.tellp() ? ", " : "") << k;
      fail(path(key), fmt::format("is not a known key (allowed here: {})", allowed.str()));
    }
  }
}

void Section::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(fmt::format("{}: key '{}' {}", file_, key, problem));
}

std::string Section::path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

YAML::Node Section::get(const std::string& key) const {
  if (!present_) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& self = node_;  // const lookup: a missing key must not be created
  const YAML::Node item = self[key];
  // `key:` with nothing under it is absent (a missing key gives a node on which only IsDefined may be asked)
  return item.IsDefined() && item.IsNull() ? YAML::Node(YAML::NodeType::Undefined) : item;
}

}  // namespace ragrasp
