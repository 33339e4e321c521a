// The processes of one job: a single process, or the ranks `mpirun -n R fsdvln ...` started
// when fsdvln was built with MPI (-DFSDVLN_MPI). Every function here works in both: with one
// process the collectives are identities, so a command is written once. No MPI type leaves
// this file's .cpp.
//
// The rules (docs/internals/core.md, "core/cluster.h"): every rank calls the collectives in the
// same order; work that can fail on one rank only (an episode, a file) is closed by agree(), which
// tells every rank whether any failed and with what, so that no rank waits for one that left.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"

namespace fsd::cluster {

// True when this binary was built with MPI.
bool builtIn();
// The words a flag says when MPI is asked for and not built in.
inline constexpr const char* kNotBuiltIn =
    "this fsdvln was built without MPI (configure with -DFSDVLN_MPI=ON, OpenMPI's "
    "libopenmpi-dev installed)";

// Called first thing in main and last: MPI is initialised only when a launcher (mpirun, srun)
// started this process, so that a plain run never touches MPI. Safe to call when not built in.
void init(int* argc, char*** argv);
void finalize();
// A build without MPI started by a launcher with more than one rank (each process would run the
// whole command into the same files): the launcher's rank count and this process's rank; 0
// ranks otherwise (and always in a build with MPI).
struct Launch {
  int ranks = 0, rank = 0;
};
Launch launchedWithoutMpi();
// Ends every rank of the job at once (MPI_Abort) with `code`; with one process, std::exit.
[[noreturn]] void abortAll(int code);

int rank();          // 0 when not distributed
int size();          // 1 when not distributed
bool distributed();  // size() > 1
inline bool isRoot() {
  return rank() == 0;
}
// "rank 1 of 3" (for messages).
std::string rankName(int r);

// An error every rank knows of (agree() threw it on each): the command line prints it once,
// at rank 0, and every rank exits with its code; no MPI_Abort is needed.
class AgreedError : public Error {
 public:
  using Error::Error;
};

// One rank's failure, for agree(): `order` decides which of several failures is reported (the
// lowest; an episode index, so that the report does not depend on timing or the rank count),
// ties by rank.
struct Failure {
  long long order = 0;
  std::string message;
};
// A collective: every rank passes its failure or none. When any failed, every rank throws
// AgreedError("rank R of N: MESSAGE") for the one reported (the message alone when not
// distributed, so that single-process errors keep their words). Returns otherwise.
void agree(const std::optional<Failure>& mine);
// The same for an exception caught with catch (...) (none: nullptr), `order` as above. Not
// distributed, the exception itself is rethrown, its type kept.
void agree(std::exception_ptr error, long long order = 0);
// The failure of `error`: its what() or "unknown error".
Failure failureOf(std::exception_ptr error, long long order = 0);

// Rank 0 receives every rank's string, in rank order (its own first); the others get {}.
std::vector<std::string> gather(const std::string& mine);
// Every rank receives rank 0's string.
std::string broadcast(const std::string& fromRoot);
// Sums element-wise over the ranks, in place, on every rank (MPI_Allreduce). The sum's
// rounding depends on the rank count (not on timing).
void allReduceSum(float* data, std::size_t n);
void allReduceSum(double* data, std::size_t n);

// A sum started now and finished by wait() (MPI_Iallreduce), so that work can go on while the
// network carries it; without MPI wait() does nothing. The buffer must outlive wait().
class PendingSum {
 public:
  PendingSum() = default;
  ~PendingSum();  // waits
  PendingSum(PendingSum&& other) noexcept;
  PendingSum& operator=(PendingSum&& other) noexcept;
  PendingSum(const PendingSum&) = delete;
  PendingSum& operator=(const PendingSum&) = delete;
  void wait();

 private:
  friend PendingSum startSum(float* data, std::size_t n);
  void* request_ = nullptr;  // an MPI_Request, owned
};
PendingSum startSum(float* data, std::size_t n);

// Bytes a rank has sent through the collectives above since the start (for the performance
// figures: the gradient volume of a training step).
unsigned long long bytesReduced();

// The indices of [0, count) that `rank` of `ranks` takes: i with i % ranks == rank (every rank
// the same share to one episode, and neighbouring episodes, often of one world, spread out).
std::vector<long long> shareOf(long long count, int rank, int ranks);

// The episode pool across the ranks: job k of `jobs` (an index of the caller's) runs on rank
// owner(k) (default k % size()), there on the pool of `options` (its threads), and run(worker,
// index) returns the job's result as bytes. Rank 0 gets every result, aligned with `jobs`; the
// other ranks get {}. `options.progress` sees this rank's share (done, total of its share).
// A failure: the job of the lowest index that failed on any rank is reported on every rank
// (agree(): "rank R of N: " + name(index) + ": " + its message; `name` may be empty, then
// "job INDEX"); not distributed, the pool's own exception comes through unchanged. With `pool`
// the jobs run on its threads (kept across calls: rounds), else on a pool made for this call.
std::vector<std::string> clusterEpisodes(
    const std::vector<long long>& jobs, const ParallelOptions& options,
    const std::function<std::string(int worker, long long index)>& run,
    const std::function<std::string(long long index)>& name = {},
    const std::function<int(std::size_t job)>& owner = {}, WorkerPool* pool = nullptr);

// `--shard i/n` (array jobs without MPI): parsed with a one-line error naming the flag.
struct Shard {
  int index = 0;  // 0-based
  int count = 1;
};
Shard parseShard(const std::string& text);
std::string shardText(const Shard& s);  // "i/n"

}  // namespace fsd::cluster
