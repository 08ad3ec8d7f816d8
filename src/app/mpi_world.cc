#include "app/mpi_world.h"

#include <cstdio>
#include <cstdlib>

#include "app/mpi_module.h"
#include "common/error.h"
#include "common/module_loader.h"

namespace recoil::app {

namespace {
#ifdef RECOIL_HAVE_MPI
bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

constexpr modules::ModuleSpec kMpiModule{
    .title = "MPI module",
    .file = RECOIL_MPI_MODULE_FILE,
    .install_dir = RECOIL_MPI_MODULE_INSTALL_DIR,
    .build_path = RECOIL_MPI_MODULE_BUILD_PATH,
    .env = "RECOIL_MPI_MODULE",
    .entry = kMpiModuleEntry,
    .version = kMpiModuleVersion,
    .purpose = "needed under mpirun; is libopenmpi3 installed?",
    .target = "recoil_mpi_module",
};
#endif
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
  mpi_ = &modules::api<MpiModuleApi>(kMpiModule);
  mpi_->init(&rank_, &size_);
  active_ = true;
#endif
}

MpiWorld::~MpiWorld() {
  if (active_) mpi_->finalize();
}

std::vector<std::string> MpiWorld::gather(const std::string& mine) const {
  if (active_ && size_ > 1) return mpi_->gather(mine);
  return {mine};
}

bool MpiWorld::broadcast_ok(bool ok) const {
  if (active_ && size_ > 1) return mpi_->broadcast(ok);
  return ok;
}

void MpiWorld::abort(int code) const {
  if (active_) mpi_->abort(code);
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
