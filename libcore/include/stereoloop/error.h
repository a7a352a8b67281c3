// The exception family stereoloop throws for runtime failures.
//
// Three tiers of failure (see docs/architecture.md):
//  - a bad configuration is reported through IsValid(std::string*) and never aborts;
//  - a runtime failure (missing file, mismatched sizes, unknown plugin, parameter out of its
//    domain) throws one of the types below, whose what() tells the user what is wrong and how to
//    fix it;
//  - a broken invariant is a programmer error and asserts.
#pragma once

#include <stdexcept>
#include <string>

namespace stereoloop {

// Base of every exception stereoloop throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A value given by the user (parameter, option, spec string) is outside what is allowed.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// A request cannot be understood: a malformed flag value, experiment-file entry or spec, or
// options that conflict. Front ends report it as a usage error (the CLI exits with 2; every other
// Error exits with 1).
class UsageError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

// A file or folder is missing, unreadable, of the wrong format or inconsistent.
class IoError : public Error {
 public:
  using Error::Error;
};

// A plugin, parameter or other name is not known. The message lists the known names.
class NotFound : public Error {
 public:
  using Error::Error;
};

// A matcher or other third-party computation failed (OpenCV exceptions are rethrown as this,
// with the parameter values attached).
class ComputeError : public Error {
 public:
  using Error::Error;
};

// A run was stopped on request before it finished: a plant's stop flag was set (the CLI sets it
// on SIGINT and SIGTERM). What the run finished is kept (its journal), and running it again
// resumes. `signal` is the signal that asked, or 0 for a request from code; the CLI exits with
// 128 + signal (130 for SIGINT, 143 for SIGTERM), or 1 for 0.
class Cancelled : public Error {
 public:
  explicit Cancelled(const std::string& what, int signal = 0) : Error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_ = 0;
};

}  // namespace stereoloop
