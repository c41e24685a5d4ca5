#pragma once
// What a call refuses with, for tests of error messages.
#include <stdexcept>
#include <string>

namespace ragrasp::test {

// The message of the std::runtime_error that `call()` throws; `if_none` when it throws none.
template <class Call>
std::string runtime_error_of(Call&& call, const std::string& if_none = "") {
  try {
    call();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return if_none;
}

}  // namespace ragrasp::test
