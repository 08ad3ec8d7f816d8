// The interface between MpiWorld (mpi_world.cc, in the program) and the MPI module
// (librecoil_mpi_module.so: Open MPI), which MpiWorld loads with dlopen only when the process
// was launched by mpirun (common/module_loader.h). A one-process run never maps libmpi or its
// dependencies (hwloc, libevent, PMIx). Built only when CMake finds MPI.
#pragma once
#include <string>
#include <vector>

namespace recoil::app {

/// Bumped whenever MpiModuleApi changes.
constexpr int kMpiModuleVersion = 1;

/// What the module exports: MPI_COMM_WORLD's few collective operations that MpiWorld uses.
struct MpiModuleApi {
  int version;
  /// Initialises MPI (unless already done) and gives this process's rank and the world's size.
  void (*init)(int* rank, int* size);
  /// MPI_Finalize.
  void (*finalize)();
  /// Every rank passes its text; rank 0 gets all of them in rank order (the others get {}).
  std::vector<std::string> (*gather)(const std::string& mine);
  /// Rank 0's `value` on every rank.
  bool (*broadcast)(bool value);
  /// MPI_Abort of every rank with `code`.
  void (*abort)(int code);
};

/// The module's entry point: extern "C" const MpiModuleApi* recoil_mpi_module();
constexpr const char* kMpiModuleEntry = "recoil_mpi_module";

}  // namespace recoil::app
