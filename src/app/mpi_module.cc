// The MPI module (mpi_module.h): MPI_COMM_WORLD's collectives for MpiWorld, the only code of
// the program that calls Open MPI. Only the entry is exported.
#include "app/mpi_module.h"

#include <mpi.h>

namespace recoil::app {
namespace {

void mpi_init(int* rank, int* size) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, rank);
  MPI_Comm_size(MPI_COMM_WORLD, size);
}

void mpi_finalize() { MPI_Finalize(); }

std::vector<std::string> mpi_gather(const std::string& mine) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int n = static_cast<int>(mine.size());
  std::vector<int> sizes(rank == 0 ? size : 0), offsets(rank == 0 ? size : 0);
  MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank == 0) {
    int total = 0;
    for (int r = 0; r < size; ++r) offsets[r] = total, total += sizes[r];
    all.resize(static_cast<size_t>(total));
  }
  MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::string> out;
  for (int r = 0; rank == 0 && r < size; ++r) out.push_back(all.substr(offsets[r], sizes[r]));
  return out;
}

bool mpi_broadcast(bool value) {
  int v = value ? 1 : 0;
  MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return v != 0;
}

void mpi_abort(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

constexpr MpiModuleApi kMpiApi{
    .version = kMpiModuleVersion,
    .init = &mpi_init,
    .finalize = &mpi_finalize,
    .gather = &mpi_gather,
    .broadcast = &mpi_broadcast,
    .abort = &mpi_abort,
};

}  // namespace
}  // namespace recoil::app

// The module's one exported symbol.
extern "C" __attribute__((visibility("default"))) const recoil::app::MpiModuleApi* recoil_mpi_module() {
  return &recoil::app::kMpiApi;
}
