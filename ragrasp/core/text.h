#pragma once
// Parsing the text formats ragrasp reads (label files, CSV and TSV tables): strict and locale-independent.
#include <charconv>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace ragrasp {

// Without leading and trailing spaces, tabs, CR and LF.
std::string_view trim(std::string_view s);

// The fields between `separator`s, each trimmed; empty fields are kept ("a,,b" has three).
std::vector<std::string_view> split(std::string_view line, char separator);
// The runs of characters between spaces and tabs; "  a  b " has two.
std::vector<std::string_view> split_whitespace(std::string_view line);

// The whole of `text` (trimmed; a leading '+' allowed) as a number; false when it is not one. Accepts
// "nan" and "inf": callers that need finite values check std::isfinite.
bool parse_number(std::string_view text, double& value);

namespace text_detail {
// The whole of `text` (trimmed; one leading '+' allowed) as a T, by std::from_chars.
template <typename T>
bool parse_whole(std::string_view text, T& value) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text.front() == '-') return false;  // "+-3"
  }
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && ec == std::errc() && end == text.data() + text.size();
}
}  // namespace text_detail

// The whole of `text` (trimmed) as an integer of type T; false when it is not one or out of T's range.
template <typename T>
bool parse_integer(std::string_view text, T& value) {
  return text_detail::parse_whole(text, value);
}

bool starts_with(std::string_view s, std::string_view prefix);
bool ends_with(std::string_view s, std::string_view suffix);

// "RAGT-3/3" -> "ragt-3-3": lower case, every run of characters other than letters and digits one '-' (none at
// either end); "model" when nothing is left. Run folders, bench files and report names use it.
std::string sanitise_model_name(const std::string& name);

// "RAGT-3/3", "ragt-3-3" and "RAGT 3 3" name the same model.
bool same_model(const std::string& a, const std::string& b);

}  // namespace ragrasp
