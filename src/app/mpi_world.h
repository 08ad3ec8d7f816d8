// The MPI world of one `recoil montecarlo` or `recoil sweep` run (Open MPI; optional at build
// time). MPI is started only when the process was launched by mpirun (its environment says
// so): only then is the MPI module (mpi_module.h, the one part of the program linked to Open
// MPI) loaded, so a plain run never maps libmpi. A build without MPI always sees one rank.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace recoil::app {

struct MpiModuleApi;

class MpiWorld {
 public:
  /// Initialises MPI when launched by mpirun and built with MPI; else one rank. Throws
  /// recoil::OutputError (exit 4) when the MPI module is needed and cannot be loaded.
  MpiWorld();
  ~MpiWorld();  ///< finalises MPI if it was initialised
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool active() const { return active_; }
  /// True if this build has MPI (the MPI module was built).
  static bool available();

  /// Every rank passes its text; rank 0 gets all of them in rank order (others get {}).
  std::vector<std::string> gather(const std::string& mine) const;
  /// Rank 0 tells every rank whether to go on (false: stop, e.g. rank 0 could not write).
  bool broadcast_ok(bool ok) const;
  /// Ends every rank with `code` (after rank 0 reported an error that the others cannot see).
  [[noreturn]] void abort(int code) const;
  /// Runs a command's body on every rank. With one rank, errors propagate as usual; with
  /// several, an error one rank sees (rank 0 cannot write) is reported and ends all of them
  /// with the project's exit code (2 input, 3 simulation, 4 output, 1 other).
  int run(const std::function<int()>& body) const;

 private:
  int rank_ = 0, size_ = 1;
  bool active_ = false;
  const MpiModuleApi* mpi_ = nullptr;  ///< set when active
};

}  // namespace recoil::app
