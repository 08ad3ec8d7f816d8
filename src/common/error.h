// Error kinds of the program (docs/architecture.md, "Errors"). Each maps to one exit code of
// docs/interface.md; they are caught only in main.
#pragma once
#include <stdexcept>
#include <string>

namespace recoil {

/// Bad input: configuration, command line, measurement file. Exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Numerical failure: non-finite state, step-size underflow, step limit, out of battery. Exit 3.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Output failure: cannot write a file, a render (OSMesa, Cairo, libpng) failed. Exit 4.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace recoil
