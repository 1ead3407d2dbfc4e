#pragma once
// Errors that reach the user. Every failure the user can cause (bad configuration, bad input
// file, impossible request) throws one of these with a message that names the file, the key
// or dataset, and the reason; the command line prints it and exits non-zero.
#include <stdexcept>
#include <string>

namespace isph {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A configuration (TOML) problem: file, key and reason.
struct ConfigError : Error {
  ConfigError(const std::string& file, const std::string& key, const std::string& reason)
      : Error(file + ": " + (key.empty() ? std::string() : "key '" + key + "': ") + reason),
        file(file), key(key), reason(reason) {}
  std::string file, key, reason;
};

// An input data problem (snapshot / ICs file): file, dataset and reason.
struct InputError : Error {
  InputError(const std::string& file, const std::string& what, const std::string& reason)
      : Error(file + ": " + (what.empty() ? std::string() : what + ": ") + reason),
        file(file), what(what), reason(reason) {}
  std::string file, what, reason;
};

}  // namespace isph
