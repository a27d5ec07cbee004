#pragma once

#include <stdexcept>
#include <string>

namespace percas {

// Base of every exception percas throws. Messages always name the file, key,
// annotator or value at fault, so that callers can show them unchanged.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A pipeline descriptor, parameter or command-line override is invalid.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// A frame, image, point cloud or side file cannot be read or written.
class IoError : public Error {
 public:
  using Error::Error;
};

// A plugin cannot be loaded or registers something that clashes.
class PluginError : public Error {
 public:
  using Error::Error;
};

// A feature structure does not match its declared type (wrong kind, enum
// value outside its domain, wrong matrix shape).
class TypeError : public Error {
 public:
  using Error::Error;
};

}  // namespace percas
