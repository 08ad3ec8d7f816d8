#include "app/mpi_world.h"

#include <cstdio>
#include <cstdlib>

#include "common/error.h"

#ifdef RECOIL_HAVE_MPI
#include <mpi.h>
#endif

namespace recoil::app {

namespace {
bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

bool MpiWorld::available() {
#ifdef RECOIL_HAVE_MPI
  return true;
#else
  return false;
#endif
}

MpiWorld::MpiWorld() {
#ifdef RECOIL_HAVE_MPI
  if (!launched_by_mpirun()) return;
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  active_ = true;
#endif
}

MpiWorld::~MpiWorld() {
#ifdef RECOIL_HAVE_MPI
  if (active_) MPI_Finalize();
#endif
}

std::vector<std::string> MpiWorld::gather(const std::string& mine) const {
#ifdef RECOIL_HAVE_MPI
  if (active_ && size_ > 1) {
    int n = static_cast<int>(mine.size());
    std::vector<int> sizes(rank_ == 0 ? size_ : 0), offsets(rank_ == 0 ? size_ : 0);
    MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string all;
    if (rank_ == 0) {
      int total = 0;
      for (int r = 0; r < size_; ++r) offsets[r] = total, total += sizes[r];
      all.resize(static_cast<size_t>(total));
    }
    MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
    std::vector<std::string> out;
    for (int r = 0; rank_ == 0 && r < size_; ++r) out.push_back(all.substr(offsets[r], sizes[r]));
    return out;
  }
#endif
  return {mine};
}

bool MpiWorld::broadcast_ok(bool ok) const {
#ifdef RECOIL_HAVE_MPI
  if (active_ && size_ > 1) {
    int v = ok ? 1 : 0;
    MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return v != 0;
  }
#endif
  return ok;
}

void MpiWorld::abort(int code) const {
#ifdef RECOIL_HAVE_MPI
  if (active_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

int MpiWorld::run(const std::function<int()>& body) const {
  if (size_ <= 1) return body();
  try {
    return body();
  } catch (const InputError& e) {
    if (rank_ == 0) std::fprintf(stderr, "recoil: input error: %s\n", e.what());
    abort(2);
  } catch (const SimulationError& e) {
    std::fprintf(stderr, "recoil: simulation failed: %s\n", e.what());
    abort(3);
  } catch (const OutputError& e) {
    std::fprintf(stderr, "recoil: output error: %s\n", e.what());
    abort(4);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "recoil: error: %s\n", e.what());
    abort(1);
  }
}

}  // namespace recoil::app
