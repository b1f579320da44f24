// The project's small exception hierarchy. Library code throws these at load/commit
// time only (never per sample); only the tools' main() catches them and sets the exit
// code. Messages name the file, the location inside it and what was expected.
#pragma once

#include <stdexcept>
#include <string>

namespace mfrt {

/// Base of every mfrt error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file could not be read or written (missing, unreadable, corrupt, unwritable).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A scene description is invalid: message carries "file: /json/pointer: what was expected".
class SceneError : public Error {
 public:
  using Error::Error;
};

/// A request the build or the data does not support (e.g. a grid type).
class UnsupportedError : public Error {
 public:
  using Error::Error;
};

}  // namespace mfrt
